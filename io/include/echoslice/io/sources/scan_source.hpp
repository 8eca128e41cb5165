#pragma once
// What every live source of scans (TCP, UDP, USB, OpenIGTLink, replay, a watched directory)
// has in common: it runs on its own IO thread, hands valid scans to a ScanQueue, counts what
// it received, accepted and rejected by reason, and stops on request. The daemon holds its
// sources through this interface and reports their counters (rates are computed from them).

#include <array>
#include <atomic>
#include <cstdint>
#include <string>

#include "echoslice/io/wire/wire_protocol.hpp"

namespace echoslice::io {

struct SourceCounters {
  std::atomic<std::uint64_t> connections{0};  // connections, devices attached, files opened
  std::atomic<std::uint64_t> bytes{0};
  std::atomic<std::uint64_t> accepted{0};
  std::array<std::atomic<std::uint64_t>, kFrameRejectionCount> rejected{};
  // A source that listens for connections (TCP): open now, refused over its limit, closed
  // for silence, and accepts that failed (descriptors exhausted: retried after a pause).
  bool listens = false;
  std::atomic<std::uint64_t> connections_open{0};
  std::atomic<std::uint64_t> connections_refused{0};
  std::atomic<std::uint64_t> connections_idle_closed{0};
  std::atomic<std::uint64_t> accept_failures{0};
  // A source that reassembles datagrams (UDP): the bytes and scans its reassembly holds now.
  bool reassembles = false;
  std::atomic<std::uint64_t> reassembly_bytes{0};
  std::atomic<std::uint64_t> reassembly_scans{0};

  std::uint64_t rejected_for(FrameRejection reason) const {
    return rejected[static_cast<std::size_t>(reason)].load();
  }
  std::uint64_t rejected_total() const {
    std::uint64_t total = 0;
    for (const auto& count : rejected) total += count.load();
    return total;
  }
  // Sources report a rejection (log, callback) before counting it: a counter seen, its report made.
  void count_rejection(FrameRejection reason) {
    rejected[static_cast<std::size_t>(reason)].fetch_add(1);
  }
};

class ScanSource {
 public:
  virtual ~ScanSource() = default;
  // What the source is, for logs and /status: "tcp listen 127.0.0.1:5600".
  virtual std::string description() const = 0;
  virtual const SourceCounters& counters() const = 0;
  // Ends the IO thread; idempotent. Scans already handed over stay in the queue.
  virtual void stop() = 0;
  // False once a finite source (a replay without loop) has handed over everything.
  virtual bool running() const { return true; }
};

}  // namespace echoslice::io
