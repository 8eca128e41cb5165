#include "echoslice/io/sources/usb_scan_source.hpp"

#include <atomic>
#include <charconv>
#include <chrono>
#include <climits>
#include <cmath>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <utility>
#include <vector>

#include <fmt/format.h>
#include <libusb.h>

#include "echoslice/io/sources/source_thread.hpp"
#include "stream_ingest.hpp"

namespace echoslice::io {

namespace {

using Clock = std::chrono::steady_clock;

constexpr std::size_t kTransfersInFlight = 4;  // the device never waits for a resubmission
constexpr std::size_t kBulkPacketBytes =
    512;  // high-speed bulk; SuperSpeed's 1024 divides 64 KiB too

std::optional<std::uint16_t> hex16(std::string_view text) {
  if (text.starts_with("0x") || text.starts_with("0X")) text.remove_prefix(2);
  if (text.empty() || text.size() > 4) return std::nullopt;
  std::uint16_t value = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value, 16);
  if (ec != std::errc() || end != text.data() + text.size()) return std::nullopt;
  return value;
}

const char* transfer_problem(libusb_transfer_status status) {
  switch (status) {
    case LIBUSB_TRANSFER_NO_DEVICE:
      return "the device went away";
    case LIBUSB_TRANSFER_STALL:
      return "the endpoint stalled";
    case LIBUSB_TRANSFER_OVERFLOW:
      return "the device sent more than a transfer holds";
    case LIBUSB_TRANSFER_ERROR:
      return "a transfer failed";
    default:
      return "a transfer ended unexpectedly";
  }
}

}  // namespace

Result<UsbDeviceId> parse_usb_device_id(std::string_view text) {
  const auto colon = text.find(':');
  const auto vendor = colon == std::string_view::npos ? std::nullopt : hex16(text.substr(0, colon));
  const auto product =
      colon == std::string_view::npos ? std::nullopt : hex16(text.substr(colon + 1));
  if (!vendor || !product) {
    return Error{
        fmt::format("USB device \"{}\": expected VENDOR:PRODUCT, two hexadecimal ids of "
                    "up to 4 digits as lsusb prints them (1234:abcd)",
                    text)};
  }
  return UsbDeviceId{*vendor, *product};
}

std::string to_string(UsbDeviceId id) {
  return fmt::format("{:04x}:{:04x}", id.vendor_id, id.product_id);
}

const char* to_string(UsbState state) {
  switch (state) {
    case UsbState::WaitingForDevice:
      return "waiting_for_device";
    case UsbState::Connected:
      return "connected";
    case UsbState::Error:
      return "error";
  }
  return "unknown";
}

UsbBulkStream::UsbBulkStream(std::string name, ScanQueue& queue, SourceCounters& counters,
                             DecoderLimits limits, std::function<void(const Rejected&)> on_rejected)
    : name_(std::move(name)),
      queue_(queue),
      counters_(counters),
      limits_(limits),
      on_rejected_(std::move(on_rejected)),
      decoder_(limits) {}

void UsbBulkStream::feed(std::span<const std::uint8_t> bytes, std::stop_token stop) {
  detail::ingest_bytes(
      decoder_, bytes, queue_, counters_, [this](const Rejected& r) { report(r); },
      std::move(stop));
}

void UsbBulkStream::end() {
  detail::end_stream(decoder_, counters_, [this](const Rejected& r) { report(r); });
  decoder_ = FrameDecoder(limits_);
}

// Names the device in the message; stream_ingest counts after this returns.
void UsbBulkStream::report(const Rejected& r) const {
  if (!on_rejected_) return;
  Rejected named = r;
  named.message = fmt::format("{}: {}", name_, r.message);
  on_rejected_(named);
}

struct UsbScanSource::Impl {
  UsbSourceOptions options;
  ScanQueue& queue;
  SourceCounters counters;
  std::string name;  // "usb 1234:abcd", "usb 1234:abcd serial X"
  UsbBulkStream stream;
  Clock::duration poll_interval{};
  libusb_context* context = nullptr;
  bool hotplug = false;
  libusb_hotplug_callback_handle hotplug_handle{};
  std::atomic<bool> arrived{false};  // a matching device was plugged in (hotplug callback)
  mutable std::mutex status_mutex;
  UsbStatus status;
  SourceThread thread;  // its token ends a push blocked on a full queue

  // While connected; the source's thread only.
  libusb_device_handle* handle = nullptr;
  std::vector<libusb_transfer*> transfers;
  std::vector<std::vector<std::uint8_t>> buffers;
  std::size_t in_flight = 0;
  bool lost = false;
  std::string lost_why;

  Impl(UsbSourceOptions o, ScanQueue& q, DecoderLimits limits,
       std::function<void(const Rejected&)> on_rejected)
      : options(std::move(o)),
        queue(q),
        name(options.serial.empty()
                 ? fmt::format("usb {}", to_string(options.device))
                 : fmt::format("usb {} serial {}", to_string(options.device), options.serial)),
        stream(name, queue, counters, limits, std::move(on_rejected)) {}

  bool stopping() const { return thread.stop_requested(); }

  std::string waiting_text() const { return fmt::format("waiting for device {}", name.substr(4)); }

  void set_status(UsbState state, std::string message) {
    std::lock_guard lock(status_mutex);
    status = {state, std::move(message)};
  }

  static int LIBUSB_CALL on_hotplug(libusb_context*, libusb_device*, libusb_hotplug_event,
                                    void* user) {
    static_cast<Impl*>(user)->arrived = true;  // opened on the source's thread, not in here
    return 0;                                  // stay registered
  }

  static void LIBUSB_CALL on_transfer(libusb_transfer* transfer) {
    static_cast<Impl*>(transfer->user_data)->transfer_done(transfer);
  }

  void transfer_done(libusb_transfer* transfer) {
    --in_flight;
    // Transfers on one endpoint complete in the order they were submitted: the bytes stay in
    // stream order, also those that complete after another failed.
    switch (transfer->status) {
      case LIBUSB_TRANSFER_COMPLETED:
      case LIBUSB_TRANSFER_TIMED_OUT:  // a partial transfer still carries its bytes
        if (transfer->actual_length > 0) {
          stream.feed(
              std::span(transfer->buffer, static_cast<std::size_t>(transfer->actual_length)),
              thread.token());
        }
        if (!lost && !stopping()) submit(transfer);
        break;
      case LIBUSB_TRANSFER_CANCELLED:
        break;
      default:
        if (!lost) {
          lost = true;
          lost_why = transfer_problem(transfer->status);
        }
        break;
    }
  }

  void submit(libusb_transfer* transfer) {
    const int r = libusb_submit_transfer(transfer);
    if (r == 0) {
      ++in_flight;
    } else if (!lost) {
      lost = true;
      lost_why = fmt::format("cannot submit a bulk transfer: {}", libusb_error_name(r));
    }
  }

  // Looks for the device and opens it; false if it is not there or cannot be used.
  bool open() {
    libusb_device** list = nullptr;
    const ssize_t n = libusb_get_device_list(context, &list);
    if (n < 0) {
      set_status(UsbState::Error, fmt::format("{}: cannot list USB devices: {}", name,
                                              libusb_error_name(static_cast<int>(n))));
      return false;
    }
    libusb_device_handle* found = nullptr;
    std::string problem;
    for (ssize_t i = 0; i < n && found == nullptr; ++i) {
      libusb_device_descriptor d{};
      if (libusb_get_device_descriptor(list[i], &d) != 0) continue;
      if (d.idVendor != options.device.vendor_id || d.idProduct != options.device.product_id) {
        continue;
      }
      libusb_device_handle* candidate = nullptr;
      const int r = libusb_open(list[i], &candidate);
      if (r != 0) {
        problem = fmt::format("cannot open {} (bus {} address {}): {}", to_string(options.device),
                              libusb_get_bus_number(list[i]), libusb_get_device_address(list[i]),
                              libusb_error_name(r));
        continue;
      }
      if (!options.serial.empty()) {
        unsigned char text[256] = {};
        const int length =
            d.iSerialNumber == 0
                ? 0
                : libusb_get_string_descriptor_ascii(candidate, d.iSerialNumber, text, sizeof text);
        const std::string serial = length > 0 ? std::string(reinterpret_cast<const char*>(text),
                                                            static_cast<std::size_t>(length))
                                              : std::string();
        if (serial != options.serial) {
          libusb_close(candidate);  // another unit of the same model
          continue;
        }
      }
      found = candidate;
    }
    libusb_free_device_list(list, 1);  // an open handle keeps its device
    if (found == nullptr) {
      if (problem.empty()) {
        set_status(UsbState::WaitingForDevice, waiting_text());
      } else {
        set_status(UsbState::Error, fmt::format("{}: {}", name, problem));
      }
      return false;
    }
    libusb_device* device = libusb_get_device(found);
    // A kernel driver bound to the interface would refuse the claim; where libusb cannot
    // detach it (not Linux), the claim says so.
    libusb_set_auto_detach_kernel_driver(found, 1);
    const int r = libusb_claim_interface(found, options.interface_number);
    if (r != 0) {
      set_status(UsbState::Error, fmt::format("{}: cannot claim interface {}: {}", name,
                                              options.interface_number, libusb_error_name(r)));
      libusb_close(found);
      return false;
    }
    handle = found;
    lost = false;
    lost_why.clear();
    counters.connections.fetch_add(1);
    set_status(
        UsbState::Connected,
        fmt::format("connected to {} (bus {} address {}), interface {} endpoint {:#04x}",
                    name.substr(4), libusb_get_bus_number(device),
                    libusb_get_device_address(device), options.interface_number, options.endpoint));
    buffers.assign(kTransfersInFlight, std::vector<std::uint8_t>(options.transfer_bytes));
    for (std::size_t i = 0; i < kTransfersInFlight; ++i) {
      libusb_transfer* transfer = libusb_alloc_transfer(0);
      if (transfer == nullptr) {
        lost = true;
        lost_why = "cannot allocate a bulk transfer";
        break;
      }
      transfers.push_back(transfer);
      // No timeout: a quiet device is waited for; stop() and unplugs cancel.
      libusb_fill_bulk_transfer(transfer, handle, options.endpoint, buffers[i].data(),
                                static_cast<int>(options.transfer_bytes), &Impl::on_transfer, this,
                                0);
      submit(transfer);
    }
    return true;
  }

  // Cancels what is in flight, waits for it, and lets the device go; a frame cut short counts.
  void close() {
    for (libusb_transfer* transfer : transfers) libusb_cancel_transfer(transfer);
    while (in_flight > 0) {
      timeval tv{0, 100000};
      libusb_handle_events_timeout_completed(context, &tv, nullptr);
    }
    for (libusb_transfer* transfer : transfers) libusb_free_transfer(transfer);
    transfers.clear();
    buffers.clear();
    libusb_release_interface(handle, options.interface_number);
    libusb_close(handle);
    handle = nullptr;
    stream.end();
    if (!stopping()) {
      set_status(UsbState::WaitingForDevice,
                 fmt::format("{} (the last connection ended: {})", waiting_text(), lost_why));
    }
  }

  void run() {
    Clock::time_point next_look = Clock::now();  // one look at the start
    while (!stopping()) {
      if (handle == nullptr && (arrived.exchange(false) || Clock::now() >= next_look)) {
        if (!open()) {
          // With hotplug, an absent device is waited for; one that refused is tried again.
          const bool retry = !hotplug || status_state() == UsbState::Error;
          next_look = retry ? Clock::now() + poll_interval : Clock::time_point::max();
        }
      }
      timeval tv{0, 100000};  // stop() interrupts the wait; this bounds it where it cannot
      libusb_handle_events_timeout_completed(context, &tv, nullptr);
      if (handle != nullptr && lost) {
        close();
        // The device may still be there (a stall, an error): look again after a while.
        next_look = Clock::now() + poll_interval;
      }
    }
    if (handle != nullptr) {
      lost_why = "stopped";
      close();
    }
  }

  UsbState status_state() const {
    std::lock_guard lock(status_mutex);
    return status.state;
  }
};

UsbScanSource::UsbScanSource(UsbSourceOptions options, ScanQueue& queue, DecoderLimits limits,
                             std::function<void(const Rejected&)> on_rejected) {
  if ((options.endpoint & 0x80u) == 0) {
    throw std::invalid_argument(
        fmt::format("ingest.usb_endpoint {:#04x} is an OUT endpoint (a bulk IN endpoint has bit "
                    "7 set: 0x81 … 0x8f)",
                    options.endpoint));
  }
  if (options.transfer_bytes == 0 || options.transfer_bytes % kBulkPacketBytes != 0 ||
      options.transfer_bytes > INT_MAX) {
    throw std::invalid_argument(fmt::format(
        "USB transfer size {} bytes: must be a positive multiple of {} (the bulk packet size)",
        options.transfer_bytes, kBulkPacketBytes));
  }
  if (!std::isfinite(options.poll_interval_s) || options.poll_interval_s <= 0.0) {
    throw std::invalid_argument(fmt::format(
        "USB poll interval {} s: must be a positive number of seconds", options.poll_interval_s));
  }
  impl_ = std::make_unique<Impl>(std::move(options), queue, limits, std::move(on_rejected));
  impl_->poll_interval = std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(impl_->options.poll_interval_s));
  impl_->status = {UsbState::WaitingForDevice, impl_->waiting_text()};
  if (const int r = libusb_init(&impl_->context); r != 0) {
    throw std::runtime_error(
        fmt::format("{}: cannot start libusb: {}", impl_->name, libusb_error_name(r)));
  }
  if (libusb_has_capability(LIBUSB_CAP_HAS_HOTPLUG) != 0) {
    impl_->hotplug =
        libusb_hotplug_register_callback(
            impl_->context, LIBUSB_HOTPLUG_EVENT_DEVICE_ARRIVED, LIBUSB_HOTPLUG_NO_FLAGS,
            impl_->options.device.vendor_id, impl_->options.device.product_id,
            LIBUSB_HOTPLUG_MATCH_ANY, &Impl::on_hotplug, impl_.get(), &impl_->hotplug_handle) == 0;
  }
  impl_->thread.start([impl = impl_.get()](std::stop_token) { impl->run(); },
                      [impl = impl_.get()] { libusb_interrupt_event_handler(impl->context); });
}

UsbScanSource::~UsbScanSource() {
  stop();
  if (impl_->hotplug) libusb_hotplug_deregister_callback(impl_->context, impl_->hotplug_handle);
  libusb_exit(impl_->context);
}

void UsbScanSource::stop() { impl_->thread.stop(); }

UsbStatus UsbScanSource::status() const {
  std::lock_guard lock(impl_->status_mutex);
  return impl_->status;
}
bool UsbScanSource::hotplug() const { return impl_->hotplug; }
std::string UsbScanSource::description() const {
  // The state too: whoever reads the daemon's status wants to know whether the device is there.
  return fmt::format("{} interface {} endpoint {:#04x} ({})", impl_->name,
                     impl_->options.interface_number, impl_->options.endpoint, status().message);
}
const SourceCounters& UsbScanSource::counters() const { return impl_->counters; }

}  // namespace echoslice::io
