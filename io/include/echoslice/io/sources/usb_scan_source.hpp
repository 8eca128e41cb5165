#pragma once
// A USB source of scans (docs/protocol.md, USB): a device that writes the wire protocol's
// byte stream to a bulk IN endpoint, read through libusb on the source's own thread and
// decoded exactly as a TCP connection is. The device may come and go: the source waits for
// it (libusb hotplug where the platform has it, else a look every poll interval), reads while
// it is there, and counts a frame cut short by an unplug as `truncated`. A full queue holds
// the source's thread, and so the device (bulk transfers are flow-controlled: nothing lost);
// stop() closes the queue to release it.

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <stop_token>
#include <string>
#include <string_view>

#include "echoslice/io/core/result.hpp"
#include "echoslice/io/core/scan_queue.hpp"
#include "echoslice/io/sources/scan_source.hpp"
#include "echoslice/io/wire/wire_protocol.hpp"

namespace echoslice::io {

struct UsbDeviceId {
  std::uint16_t vendor_id = 0;
  std::uint16_t product_id = 0;
  bool operator==(const UsbDeviceId&) const = default;
};

// "1234:abcd" (hexadecimal, as lsusb prints them) → ids; the error quotes the text.
Result<UsbDeviceId> parse_usb_device_id(std::string_view text);
std::string to_string(UsbDeviceId id);  // "1234:abcd"

struct UsbSourceOptions {
  UsbDeviceId device;                     // ingest.usb_device
  std::string serial;                     // ingest.usb_serial; empty: the first device with the id
  std::uint8_t interface_number = 0;      // ingest.usb_interface
  std::uint8_t endpoint = 0x81;           // ingest.usb_endpoint: bulk IN (bit 7 set)
  std::size_t transfer_bytes = 64 << 10;  // per bulk transfer; a multiple of 512 (the packet size)
  double poll_interval_s = 1.0;           // looking for the device without hotplug
};

// Whether the device is there, for /status.
enum class UsbState { WaitingForDevice, Connected, Error };
const char* to_string(UsbState state);

struct UsbStatus {
  UsbState state = UsbState::WaitingForDevice;
  std::string message;  // "waiting for device 1234:abcd", "connected to 1234:abcd (bus 1 …)"
};

// The path from a bulk IN endpoint's bytes to the queue, apart from libusb so that it can be
// tested without a device: the bytes of one connection (attach to unplug) go through one
// FrameDecoder, in packets of any size, as a TCP connection's do.
class UsbBulkStream {
 public:
  // `name` prefixes messages ("usb 1234:abcd"); queue and counters outlive this.
  UsbBulkStream(std::string name, ScanQueue& queue, SourceCounters& counters, DecoderLimits limits,
                std::function<void(const Rejected&)> on_rejected);

  // One completed bulk transfer's bytes: counted, decoded, valid scans handed over (this
  // blocks while the queue is full; a request on `stop` ends the wait, and the scan is then
  // not counted).
  void feed(std::span<const std::uint8_t> bytes, std::stop_token stop = {});
  // The device went away (or the source stops): a frame cut short counts as truncated, and
  // the next connection starts a fresh stream.
  void end();

 private:
  void report(const Rejected& r) const;

  std::string name_;
  ScanQueue& queue_;
  SourceCounters& counters_;
  DecoderLimits limits_;
  std::function<void(const Rejected&)> on_rejected_;
  FrameDecoder decoder_;
};

class UsbScanSource final : public ScanSource {
 public:
  // Starts libusb and the source's thread; the device need not be there. Throws
  // std::invalid_argument for bad options (an OUT endpoint, a transfer size not a multiple of
  // 512) and std::runtime_error if libusb cannot start.
  UsbScanSource(UsbSourceOptions options, ScanQueue& queue, DecoderLimits limits = {},
                std::function<void(const Rejected&)> on_rejected = {});
  ~UsbScanSource();  // stops and joins the thread
  UsbScanSource(const UsbScanSource&) = delete;
  UsbScanSource& operator=(const UsbScanSource&) = delete;

  UsbStatus status() const;
  bool hotplug() const;  // whether libusb reports arrivals here (else it looks every interval)
  // "usb 1234:abcd interface 0 endpoint 0x81"
  std::string description() const override;
  // `connections`: times the device was opened.
  const SourceCounters& counters() const override;
  void stop() override;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace echoslice::io
