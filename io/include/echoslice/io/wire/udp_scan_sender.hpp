#pragma once
// Sends scans to a UDP scan source (docs/protocol.md, UDP): each scan's frame is cut into
// datagrams of at most `datagram_bytes` and sent in order. Nothing is acknowledged: what the
// network or the receiver's buffer drops, the receiver counts as fragment_lost.

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>

#include "echoslice/io/core/result.hpp"
#include "echoslice/io/core/scan.hpp"
#include "echoslice/io/wire/udp_fragments.hpp"

namespace echoslice::io {

struct UdpSenderOptions {
  // Per datagram, the 28-byte fragment header included; kFragmentHeaderBytes + 1 …
  // kMaxDatagramBytes. The default suits loopback; 1400 avoids IP fragmentation on a LAN.
  std::size_t datagram_bytes = kDefaultDatagramBytes;
};

class UdpScanSender {
 public:
  // Resolves `host`:`port`. Throws std::runtime_error naming them if it cannot, and
  // std::invalid_argument for a datagram size out of range.
  UdpScanSender(const std::string& host, std::uint16_t port, UdpSenderOptions options = {});
  ~UdpScanSender();
  UdpScanSender(const UdpScanSender&) = delete;
  UdpScanSender& operator=(const UdpScanSender&) = delete;

  // Encodes and sends one scan. An error names the destination: the send failed, or an
  // earlier datagram was refused (nobody listens there: the kernel's ICMP report).
  Status send(const Scan& scan);
  // Sends a frame as it is (encode_scan's output, or any bytes, for tests).
  Status send_frame(std::span<const std::uint8_t> frame);

  std::string destination() const;  // "udp://127.0.0.1:5601"
  std::uint64_t datagrams_sent() const;
  std::uint64_t bytes_sent() const;  // datagram bytes, fragment headers included

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace echoslice::io
