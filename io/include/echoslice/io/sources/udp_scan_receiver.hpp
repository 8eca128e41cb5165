#pragma once
// A UDP source of scans (docs/protocol.md, UDP): receives fragments on one Boost.Asio IO
// thread, reassembles each sender's frames (UdpReassembly: bounded in bytes and time),
// decodes them as the TCP source does, and hands valid scans to a ScanQueue, each sender's in
// order. A scan missing a fragment is dropped and counted as `fragment_lost` (when a newer
// scan of that sender completes, when it is not complete within the reassembly timeout, or
// when the sender's or all senders' open scans are over their bounds), as is one overtaken by
// a newer scan; bad datagrams are counted by reason. UDP has no
// backpressure: a full queue holds the IO thread, the socket's receive buffer absorbs what
// arrives meanwhile, and what overflows it is lost (and counted as fragment_lost). stop()
// closes the queue to release the IO thread.

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "echoslice/io/core/scan_queue.hpp"
#include "echoslice/io/sources/scan_source.hpp"
#include "echoslice/io/wire/udp_reassembly.hpp"
#include "echoslice/io/wire/wire_protocol.hpp"

namespace echoslice::io {

struct UdpReceiverOptions {
  // Timeout and bounds (udp_reassembly.hpp); its max_body_bytes is the decoder limits'.
  UdpReassemblyOptions reassembly;
  // SO_RCVBUF asked for, best effort: the kernel may grant less (net.core.rmem_max); see
  // receive_buffer_bytes() (source.receive_buffer_bytes).
  std::size_t receive_buffer_bytes = 8u << 20;
};

class UdpScanReceiver final : public ScanSource {
 public:
  // Binds `address`:`port` (port 0: any free one; see port()). Throws std::runtime_error
  // naming the address if it cannot bind there, std::invalid_argument for bad options.
  UdpScanReceiver(const std::string& address, std::uint16_t port, ScanQueue& queue,
                  DecoderLimits limits = {}, std::function<void(const Rejected&)> on_rejected = {},
                  UdpReceiverOptions options = {});
  ~UdpScanReceiver();  // stops and joins the IO thread
  UdpScanReceiver(const UdpScanReceiver&) = delete;
  UdpScanReceiver& operator=(const UdpScanReceiver&) = delete;

  std::uint16_t port() const;
  // The socket receive buffer the kernel granted (Linux reports twice what it accounts).
  std::size_t receive_buffer_bytes() const;
  std::string description() const override;
  // `connections`: senders heard (one silent for a minute with nothing in reassembly is
  // forgotten and counts again when it returns); `reassembly_bytes` and `reassembly_scans`:
  // what the reassembly holds now.
  const SourceCounters& counters() const override;
  void stop() override;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace echoslice::io
