#include "echoslice/io/udp_scan_receiver.hpp"

#include <sys/socket.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <climits>
#include <cmath>
#include <deque>
#include <map>
#include <optional>
#include <stdexcept>
#include <thread>
#include <utility>  // boost 1.74 asio needs std::exchange before it
#include <vector>

#include <fmt/format.h>
#include <boost/asio.hpp>

#include "echoslice/io/udp_fragments.hpp"

namespace echoslice::io {

namespace asio = boost::asio;
using asio::ip::udp;
using Clock = std::chrono::steady_clock;

namespace {

// Scan ids of a sender completed or dropped lately: fragments of them that come after
// (duplicates, stragglers) are ignored rather than opening a scan that could only be lost.
constexpr std::size_t kFinishedIdsKept = 64;
// A sender with nothing in reassembly silent this long is forgotten, so that a flood of
// senders (or spoofed source ports) cannot grow the table without bound.
constexpr auto kSenderForgotten = std::chrono::seconds(60);

// Serial-number order (RFC 1982): ids keep their order across the u32 wrap.
bool older(std::uint32_t a, std::uint32_t b) { return static_cast<std::int32_t>(a - b) < 0; }

std::string endpoint_text(const udp::endpoint& e) {
  if (e.address().is_v6()) return fmt::format("[{}]:{}", e.address().to_string(), e.port());
  return fmt::format("{}:{}", e.address().to_string(), e.port());
}

struct Fragment {
  std::uint32_t offset = 0;
  std::vector<std::uint8_t> bytes;
};

struct Assembly {
  std::uint32_t scan_id = 0;
  std::uint32_t count = 0;
  std::uint32_t frame_bytes = 0;
  std::map<std::uint32_t, Fragment> fragments;  // by index
  std::uint64_t received_bytes = 0;
  std::uint64_t stream_offset = 0;  // the sender's datagram bytes before its first fragment
  Clock::time_point last_fragment;
};

struct Sender {
  std::string name;                  // "127.0.0.1:40312", for messages
  std::vector<Assembly> assemblies;  // in the order their first fragments came
  std::deque<std::uint32_t> finished;
  std::optional<std::uint32_t> newest_completed;
  std::uint64_t bytes = 0;
  Clock::time_point last_heard;
};

}  // namespace

struct UdpScanReceiver::Impl {
  asio::io_context context;
  udp::socket socket{context};
  asio::steady_timer timer{context};
  ScanQueue& queue;
  DecoderLimits limits;
  std::function<void(const Rejected&)> on_rejected;
  UdpReceiverOptions options;
  Clock::duration timeout{};
  SourceCounters counters;
  std::stop_source stopping;  // ends a push blocked on a full queue (which others may share)
  std::thread thread;
  std::string address;
  std::uint16_t port = 0;
  std::size_t receive_buffer = 0;
  std::array<std::uint8_t, 65536> buffer{};  // above the largest UDP payload
  udp::endpoint from;
  std::map<udp::endpoint, Sender> senders;

  Impl(ScanQueue& q, DecoderLimits l, std::function<void(const Rejected&)> report,
       UdpReceiverOptions o)
      : queue(q), limits(l), on_rejected(std::move(report)), options(o) {}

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
    const auto period = std::clamp<Clock::duration>(timeout / 4, std::chrono::milliseconds(5),
                                                    std::chrono::milliseconds(250));
    timer.expires_after(period);
    timer.async_wait([this](boost::system::error_code ec) {
      if (ec) return;  // stopped
      expire(Clock::now());
      tick();
    });
  }

  void mark_finished(Sender& s, std::uint32_t scan_id) {
    s.finished.push_back(scan_id);
    if (s.finished.size() > kFinishedIdsKept) s.finished.pop_front();
  }

  void lose(Sender& s, const Assembly& a, const std::string& why) {
    reject({FrameRejection::FragmentLost,
            fmt::format("udp {}: scan {}: {} of {} fragments ({} of {} bytes) arrived; {}; scan "
                        "dropped",
                        s.name, a.scan_id, a.fragments.size(), a.count, a.received_bytes,
                        a.frame_bytes, why),
            a.stream_offset, a.received_bytes});
    mark_finished(s, a.scan_id);
  }

  void expire(Clock::time_point now) {
    for (auto it = senders.begin(); it != senders.end();) {
      Sender& s = it->second;
      for (auto a = s.assemblies.begin(); a != s.assemblies.end();) {
        if (now - a->last_fragment >= timeout) {
          lose(s, *a,
               fmt::format("no fragment for {} s (ingest.udp_reassembly_timeout_s)",
                           options.reassembly_timeout_s));
          a = s.assemblies.erase(a);
        } else {
          ++a;
        }
      }
      if (s.assemblies.empty() && now - s.last_heard > kSenderForgotten) {
        it = senders.erase(it);
      } else {
        ++it;
      }
    }
  }

  void on_datagram(std::span<const std::uint8_t> bytes) {
    const Clock::time_point now = Clock::now();
    auto [it, added] = senders.try_emplace(from);
    Sender& s = it->second;
    if (added) {
      s.name = endpoint_text(from);
      counters.connections.fetch_add(1);
    }
    const std::uint64_t offset = s.bytes;
    s.bytes += bytes.size();
    s.last_heard = now;
    auto parsed = parse_fragment(bytes, limits.max_body_bytes);
    if (const auto* problem = std::get_if<FragmentProblem>(&parsed)) {
      reject({problem->reason,
              fmt::format("udp {}: {}; datagram dropped", s.name, problem->message), offset,
              bytes.size()});
      return;
    }
    const UdpFragment& f = std::get<UdpFragment>(parsed);
    if (std::find(s.finished.begin(), s.finished.end(), f.scan_id) != s.finished.end()) {
      return;  // a duplicate of a scan handed over, or a straggler of one counted as lost
    }
    auto a = std::find_if(s.assemblies.begin(), s.assemblies.end(),
                          [&](const Assembly& x) { return x.scan_id == f.scan_id; });
    if (a == s.assemblies.end() && s.newest_completed && older(f.scan_id, *s.newest_completed) &&
        *s.newest_completed - f.scan_id <= kFinishedIdsKept) {
      // Overtaken: handing it over now would put it after a newer scan.
      reject({FrameRejection::FragmentLost,
              fmt::format("udp {}: scan {}: its first fragment came after scan {} completed; "
                          "scan dropped",
                          s.name, f.scan_id, *s.newest_completed),
              offset, bytes.size()});
      mark_finished(s, f.scan_id);
      return;
    }
    if (a == s.assemblies.end()) {
      if (s.assemblies.size() >= options.max_scans_in_reassembly) {
        lose(s, s.assemblies.front(),
             fmt::format("more than {} of the sender's scans in reassembly "
                         "(ingest.udp_max_scans_in_reassembly)",
                         options.max_scans_in_reassembly));
        s.assemblies.erase(s.assemblies.begin());
      }
      Assembly opened;
      opened.scan_id = f.scan_id;
      opened.count = f.count;
      opened.frame_bytes = f.frame_bytes;
      opened.stream_offset = offset;
      s.assemblies.push_back(std::move(opened));
      a = s.assemblies.end() - 1;
    } else if (a->count != f.count || a->frame_bytes != f.frame_bytes) {
      reject({FrameRejection::Malformed,
              fmt::format("udp {}: scan {} fragment {}: {} fragments of a {}-byte frame, earlier "
                          "fragments said {} of {} bytes; datagram dropped",
                          s.name, f.scan_id, f.index, f.count, f.frame_bytes, a->count,
                          a->frame_bytes),
              offset, bytes.size()});
      return;
    }
    a->last_fragment = now;
    if (a->fragments.contains(f.index)) return;  // a duplicate
    a->fragments.emplace(
        f.index, Fragment{f.offset, std::vector<std::uint8_t>(f.payload.begin(), f.payload.end())});
    a->received_bytes += f.payload.size();
    if (a->fragments.size() < a->count) return;
    Assembly done = std::move(*a);
    s.assemblies.erase(a);
    complete(s, std::move(done));
  }

  void complete(Sender& s, Assembly done) {
    // One sender's datagrams mostly arrive in order: an older scan still open when a newer one
    // completes has lost a fragment, and waiting for it would hand scans over out of order.
    for (auto a = s.assemblies.begin(); a != s.assemblies.end();) {
      if (older(a->scan_id, done.scan_id)) {
        lose(s, *a, fmt::format("scan {} completed after it", done.scan_id));
        a = s.assemblies.erase(a);
      } else {
        ++a;
      }
    }
    mark_finished(s, done.scan_id);
    if (!s.newest_completed || older(*s.newest_completed, done.scan_id)) {
      s.newest_completed = done.scan_id;
    }
    const auto malformed = [&](const std::string& why) {
      reject({FrameRejection::Malformed,
              fmt::format("udp {}: scan {}: {}; scan dropped", s.name, done.scan_id, why),
              done.stream_offset, done.received_bytes});
    };
    std::vector<std::uint8_t> frame;
    frame.reserve(done.frame_bytes);
    for (const auto& [index, fragment] : done.fragments) {
      if (fragment.offset != frame.size()) {
        return malformed(
            fmt::format("fragment {} starts at frame byte {}, the fragments before "
                        "it end at {} (fragments must tile the frame)",
                        index, fragment.offset, frame.size()));
      }
      frame.insert(frame.end(), fragment.bytes.begin(), fragment.bytes.end());
    }
    if (frame.size() != done.frame_bytes) {
      return malformed(fmt::format("the fragments hold {} bytes of the {}-byte frame", frame.size(),
                                   done.frame_bytes));
    }
    // The frame decodes as a stream of its own: whatever is wrong with it stays in this scan.
    FrameDecoder decoder(limits);
    decoder.feed(frame);
    const auto rejected = [&](Rejected r) {
      if (r.message.starts_with("stream byte ")) r.message.replace(0, 6, "frame");
      r.message = fmt::format("udp {}: scan {}: {}", s.name, done.scan_id, r.message);
      r.stream_offset = done.stream_offset;  // frame bytes and datagram bytes differ
      reject(r);
    };
    while (auto event = decoder.next()) {
      if (auto* scan = std::get_if<DecodedScan>(&*event)) {
        // Counted before the hand-over, so whoever takes the scan sees it counted.
        counters.accepted.fetch_add(1);
        if (!queue.push(std::move(scan->scan), stopping.get_token())) {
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
  if (!std::isfinite(options.reassembly_timeout_s) || options.reassembly_timeout_s <= 0.0) {
    throw std::invalid_argument(
        fmt::format("ingest.udp_reassembly_timeout_s = {}: must be a positive number of seconds",
                    options.reassembly_timeout_s));
  }
  if (options.max_scans_in_reassembly == 0) {
    throw std::invalid_argument("ingest.udp_max_scans_in_reassembly = 0: must be at least 1");
  }
  impl_->timeout = std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(options.reassembly_timeout_s));
  boost::system::error_code ec;
  const auto ip = asio::ip::make_address(address, ec);
  if (ec) throw std::runtime_error(fmt::format("ingest.udp_address {}: {}", address, ec.message()));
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
  impl_->thread = std::thread([this] { impl_->context.run(); });
}

UdpScanReceiver::~UdpScanReceiver() { stop(); }

void UdpScanReceiver::stop() {
  if (!impl_->thread.joinable()) return;
  impl_->stopping.request_stop();  // a push blocked on a full queue must return
  asio::post(impl_->context, [this] {
    boost::system::error_code ignored;
    impl_->socket.close(ignored);
    impl_->timer.cancel();
  });
  impl_->context.stop();
  impl_->thread.join();
}

std::uint16_t UdpScanReceiver::port() const { return impl_->port; }
std::size_t UdpScanReceiver::receive_buffer_bytes() const { return impl_->receive_buffer; }
std::string UdpScanReceiver::description() const {
  return fmt::format("udp listen {}:{}", impl_->address, impl_->port);
}
const SourceCounters& UdpScanReceiver::counters() const { return impl_->counters; }

}  // namespace echoslice::io
