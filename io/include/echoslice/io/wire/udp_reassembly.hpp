#pragma once
// Reassembly of UDP fragments into wire-protocol frames (docs/protocol.md, UDP), apart from
// any socket: datagrams in, whole frames and rejections out. Memory is bounded in bytes per
// sender and in total, each scan charged on its first fragment for its whole frame and the
// bookkeeping of every fragment it declares; a fragment that overlaps another or leaves no
// room for the fragments it must tile with is rejected on arrival; a scan must complete within
// the timeout of its first fragment, however its fragments trickle in.

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "echoslice/io/wire/wire_protocol.hpp"

namespace echoslice::io {

struct UdpReassemblyOptions {
  // A scan not complete this long after its first fragment is lost
  // (source.reassembly_timeout_s of a udp source).
  double timeout_s = 1.0;
  // A sender's scans open at once; one more drops its oldest (source.max_scans_in_reassembly).
  std::size_t max_scans_per_sender = 4;
  // Bytes one sender's open scans may hold (source.max_reassembly_bytes_per_sender) ...
  std::uint64_t max_bytes_per_sender = 64u << 20;
  // ... and all senders' together (source.max_reassembly_bytes).
  std::uint64_t max_bytes = 256u << 20;
  // A frame's body above this is oversized (ingest.max_frame_bytes).
  std::uint32_t max_body_bytes = 256u << 20;
};

// What one open scan is charged per fragment it declares, beside its frame's bytes: the
// bookkeeping of a fragment (a tree node), so that a frame of many tiny fragments is
// charged for what it may cost.
inline constexpr std::uint64_t kReassemblyBytesPerFragment = 64;

// A whole frame, fragments in place; to be decoded by a FrameDecoder.
struct ReassembledFrame {
  std::string sender;  // "127.0.0.1:40312"
  std::uint32_t scan_id = 0;
  std::uint64_t stream_offset = 0;  // the sender's datagram bytes before its first fragment
  std::unique_ptr<std::uint8_t[]> bytes;
  std::uint32_t size = 0;
  std::span<const std::uint8_t> frame() const { return {bytes.get(), size}; }
};

// A rejection's message names the sender ("udp 127.0.0.1:40312: …").
using ReassemblyEvent = std::variant<ReassembledFrame, Rejected>;

class UdpReassembly {
 public:
  using Clock = std::chrono::steady_clock;

  // Throws std::invalid_argument naming the option for options out of range.
  explicit UdpReassembly(UdpReassemblyOptions options);
  ~UdpReassembly();
  UdpReassembly(UdpReassembly&&) noexcept;
  UdpReassembly& operator=(UdpReassembly&&) noexcept;

  // One datagram from `sender` (its address and port as text) arriving at `now`.
  std::vector<ReassemblyEvent> on_datagram(std::string_view sender,
                                           std::span<const std::uint8_t> datagram,
                                           Clock::time_point now);
  // Drops the scans whose time ran out, and forgets senders silent for a minute with nothing
  // open. Call a few times per timeout.
  std::vector<ReassemblyEvent> expire(Clock::time_point now);

  std::uint64_t bytes_held() const;  // charged to the scans open now (≤ max_bytes)
  std::size_t scans_held() const;
  std::uint64_t senders_heard() const;  // senders seen, a forgotten one counted again
  const UdpReassemblyOptions& options() const;

 private:
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace echoslice::io
