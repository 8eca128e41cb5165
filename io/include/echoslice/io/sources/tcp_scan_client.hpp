#pragma once
// A TCP source that connects out (to an acquisition machine that serves scans in the wire
// protocol, docs/protocol.md) instead of listening, and reconnects: when the server is not up
// yet, refuses, or the connection breaks, it tries again every `reconnect_interval`. A frame
// cut short by a broken connection counts as `truncated`; the next connection starts a fresh
// stream. One Boost.Asio IO thread; a full queue holds it (backpressure on the server).

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "echoslice/io/core/scan_queue.hpp"
#include "echoslice/io/sources/scan_source.hpp"
#include "echoslice/io/wire/wire_protocol.hpp"

namespace echoslice::io {

struct TcpClientOptions {
  std::string host;
  std::uint16_t port = 0;
  std::chrono::milliseconds reconnect_interval{1000};
  DecoderLimits limits;
};

class TcpScanClient final : public ScanSource {
 public:
  TcpScanClient(TcpClientOptions options, ScanQueue& queue,
                std::function<void(const Rejected&)> on_rejected = {});
  ~TcpScanClient() override;  // stops and joins the IO thread
  TcpScanClient(const TcpScanClient&) = delete;
  TcpScanClient& operator=(const TcpScanClient&) = delete;

  // "tcp connect host:port (connected)", or "(connecting: <the last error>)".
  std::string description() const override;
  const SourceCounters& counters() const override;
  // Ends the IO thread. Closes the queue (a hand-over blocked on a full queue must return):
  // the daemon closes it first anyway when it shuts down.
  void stop() override;
  bool connected() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace echoslice::io
