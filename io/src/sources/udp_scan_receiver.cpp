#include "echoslice/io/sources/udp_scan_receiver.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <climits>
#include <stdexcept>
#include <utility>  // boost 1.74 asio needs std::exchange before it
#include <vector>

#include <fmt/format.h>
#include <sys/socket.h>
#include <boost/asio.hpp>

#include "echoslice/io/sources/source_thread.hpp"
#include "echoslice/io/wire/udp_reassembly.hpp"

namespace echoslice::io {

namespace asio = boost::asio;
using asio::ip::udp;
using Clock = std::chrono::steady_clock;

namespace {

std::string endpoint_text(const udp::endpoint& e) {
  if (e.address().is_v6()) return fmt::format("[{}]:{}", e.address().to_string(), e.port());
  return fmt::format("{}:{}", e.address().to_string(), e.port());
}

UdpReassemblyOptions reassembly_options(const UdpReceiverOptions& o, const DecoderLimits& limits) {
  UdpReassemblyOptions r = o.reassembly;
  r.max_body_bytes = limits.max_body_bytes;
  return r;
}

}  // namespace

struct UdpScanReceiver::Impl {
  asio::io_context context;
  udp::socket socket{context};
  asio::steady_timer timer{context};
  ScanQueue& queue;
  DecoderLimits limits;
  std::function<void(const Rejected&)> on_rejected;
  UdpReceiverOptions options;
  UdpReassembly reassembly;
  SourceCounters counters;
  SourceThread thread;  // runs the context; its token ends a push blocked on a full queue
  std::string address;
  std::uint16_t port = 0;
  std::size_t receive_buffer = 0;
  std::array<std::uint8_t, 65536> buffer{};  // above the largest UDP payload
  udp::endpoint from;
  udp::endpoint named;  // the sender `from_name` names, so that a datagram is named once
  std::string from_name;

  Impl(ScanQueue& q, DecoderLimits l, std::function<void(const Rejected&)> report,
       UdpReceiverOptions o)
      : queue(q),
        limits(l),
        on_rejected(std::move(report)),
        options(o),
        reassembly(reassembly_options(o, l)) {
    counters.reassembles = true;
  }

  void reject(const Rejected& r) {
    if (on_rejected) on_rejected(r);  // reported before counted: a counter seen, its report made
    counters.count_rejection(r.reason);
  }

  void receive() {
    socket.async_receive_from(asio::buffer(buffer), from,
                              [this](boost::system::error_code ec, std::size_t n) {
                                if (ec == asio::error::operation_aborted || !socket.is_open()) {
                                  return;  // stopped
                                }
                                if (!ec) {
                                  counters.bytes.fetch_add(n);
                                  on_datagram(std::span(buffer.data(), n));
                                }
                                // Another error (an ICMP report) leaves the socket usable.
                                receive();
                              });
  }

  // Checks the reassembly timeout a few times per timeout.
  void tick() {
    const auto period = std::clamp<Clock::duration>(
        std::chrono::duration_cast<Clock::duration>(
            std::chrono::duration<double>(options.reassembly.timeout_s / 4)),
        std::chrono::milliseconds(5), std::chrono::milliseconds(250));
    timer.expires_after(period);
    timer.async_wait([this](boost::system::error_code ec) {
      if (ec) return;  // stopped
      handle(reassembly.expire(Clock::now()));
      tick();
    });
  }

  void on_datagram(std::span<const std::uint8_t> bytes) {
    if (from_name.empty() || from != named) {
      named = from;
      from_name = endpoint_text(from);
    }
    handle(reassembly.on_datagram(from_name, bytes, Clock::now()));
  }

  void handle(std::vector<ReassemblyEvent> events) {
    counters.connections.store(reassembly.senders_heard());
    counters.reassembly_bytes.store(reassembly.bytes_held());
    counters.reassembly_scans.store(reassembly.scans_held());
    for (ReassemblyEvent& event : events) {
      if (auto* frame = std::get_if<ReassembledFrame>(&event)) {
        decode(*frame);
      } else {
        reject(std::get<Rejected>(event));
      }
    }
  }

  // The frame decodes as a stream of its own: whatever is wrong with it stays in this scan.
  void decode(const ReassembledFrame& done) {
    FrameDecoder decoder(limits);
    decoder.feed(done.frame());
    const auto rejected = [&](Rejected r) {
      if (r.message.starts_with("stream byte ")) r.message.replace(0, 6, "frame");
      r.message = fmt::format("udp {}: scan {}: {}", done.sender, done.scan_id, r.message);
      r.stream_offset = done.stream_offset;  // frame bytes and datagram bytes differ
      reject(r);
    };
    while (auto event = decoder.next()) {
      if (auto* scan = std::get_if<DecodedScan>(&*event)) {
        // Counted before the hand-over, so whoever takes the scan sees it counted.
        counters.accepted.fetch_add(1);
        if (!queue.push(std::move(scan->scan), thread.token())) {
          counters.accepted.fetch_sub(1);  // shutting down
        }
      } else {
        rejected(std::get<Rejected>(std::move(*event)));
      }
    }
    for (Rejected& r : decoder.finish()) rejected(std::move(r));
  }
};

UdpScanReceiver::UdpScanReceiver(const std::string& address, std::uint16_t port, ScanQueue& queue,
                                 DecoderLimits limits,
                                 std::function<void(const Rejected&)> on_rejected,
                                 UdpReceiverOptions options)
    : impl_(std::make_unique<Impl>(queue, limits, std::move(on_rejected), options)) {
  boost::system::error_code ec;
  const auto ip = asio::ip::make_address(address, ec);
  if (ec) throw std::runtime_error(fmt::format("udp listen {}: {}", address, ec.message()));
  const udp::endpoint endpoint(ip, port);
  impl_->socket.open(endpoint.protocol(), ec);
  if (!ec) impl_->socket.bind(endpoint, ec);
  if (ec) {
    throw std::runtime_error(
        fmt::format("cannot receive scans on udp {}:{}: {}", address, port, ec.message()));
  }
  // A large receive buffer absorbs bursts (a scan's fragments arrive back to back) while the
  // IO thread decodes. Best effort: a privileged process may pass net.core.rmem_max
  // (SO_RCVBUFFORCE), any other gets at most that.
  const int wanted = static_cast<int>(std::min<std::size_t>(options.receive_buffer_bytes, INT_MAX));
  bool forced = false;
#ifdef SO_RCVBUFFORCE
  forced = ::setsockopt(impl_->socket.native_handle(), SOL_SOCKET, SO_RCVBUFFORCE, &wanted,
                        sizeof wanted) == 0;
#endif
  if (!forced) impl_->socket.set_option(asio::socket_base::receive_buffer_size(wanted), ec);
  asio::socket_base::receive_buffer_size granted;
  impl_->socket.get_option(granted, ec);
  impl_->receive_buffer = ec ? 0 : static_cast<std::size_t>(granted.value());
  impl_->address = address;
  impl_->port = impl_->socket.local_endpoint().port();
  impl_->receive();
  impl_->tick();
  impl_->thread.start([this](std::stop_token) { impl_->context.run(); },
                      [this] {
                        asio::post(impl_->context, [this] {
                          boost::system::error_code ignored;
                          impl_->socket.close(ignored);
                          impl_->timer.cancel();
                        });
                        impl_->context.stop();
                      });
}

UdpScanReceiver::~UdpScanReceiver() { stop(); }

void UdpScanReceiver::stop() {
  impl_->thread.stop();  // a push blocked on a full queue returns on the thread's token
}

std::uint16_t UdpScanReceiver::port() const { return impl_->port; }
std::size_t UdpScanReceiver::receive_buffer_bytes() const { return impl_->receive_buffer; }
std::string UdpScanReceiver::description() const {
  return fmt::format("udp listen {}:{}", impl_->address, impl_->port);
}
const SourceCounters& UdpScanReceiver::counters() const { return impl_->counters; }

}  // namespace echoslice::io
