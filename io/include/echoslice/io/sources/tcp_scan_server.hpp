#pragma once
// A TCP source of scans (docs/protocol.md): listens, and decodes each connection's byte
// stream on one Boost.Asio IO thread; valid scans go to a ScanQueue, rejections are counted
// by reason and reported. A connection that ends mid-frame counts as `truncated`; the server
// keeps listening. A full queue holds the IO thread, and so every connection (backpressure
// for all senders, no scan dropped); stop() ends a hand-over blocked on it. Connections over
// the limit are closed as they come, silent ones after the idle timeout, and an accept that
// fails for want of descriptors is retried after a pause (accept_failures.hpp).

#include <array>
#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "echoslice/io/core/scan_queue.hpp"
#include "echoslice/io/net/accept_failures.hpp"
#include "echoslice/io/sources/scan_source.hpp"
#include "echoslice/io/wire/wire_protocol.hpp"

namespace echoslice::io {

struct TcpServerOptions {
  // Senders connected at once; one more is closed as it comes (source.max_connections).
  std::uint32_t max_connections = 64;
  // A connection that sends nothing this long is closed; 0: never (source.idle_timeout_s).
  double idle_timeout_s = 60.0;
  AcceptPolicy accept;
  // Takes the server's notices (connections refused, closed for silence, accepts failing),
  // each kind at most once per accept.log_interval.
  std::function<void(const std::string&)> log;
};

class TcpScanServer final : public ScanSource {
 public:
  // Binds `address`:`port` (port 0: any free one; see port()). Throws std::runtime_error
  // naming the address if it cannot listen there (a start-up error), std::invalid_argument for
  // bad options.
  TcpScanServer(const std::string& address, std::uint16_t port, ScanQueue& queue,
                DecoderLimits limits = {}, std::function<void(const Rejected&)> on_rejected = {},
                TcpServerOptions options = {});
  ~TcpScanServer();  // stops and joins the IO thread
  TcpScanServer(const TcpScanServer&) = delete;
  TcpScanServer& operator=(const TcpScanServer&) = delete;

  std::uint16_t port() const;
  std::string description() const override;
  const SourceCounters& counters() const override;
  void stop() override;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace echoslice::io
