#pragma once
// The UDP fragment layout (docs/protocol.md, UDP): a wire-protocol frame too large for one
// datagram travels as fragments, each a 28-byte header followed by a slice of the frame.
// `fragment_frame` cuts a frame into datagrams (the sender); `parse_fragment` reads one
// datagram's header and says why when it is not a fragment (the receiver).

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <variant>
#include <vector>

#include "echoslice/io/wire/wire_protocol.hpp"

namespace echoslice::io {

inline constexpr std::uint8_t kFragmentMagic[4] = {'E', 'S', 'L', 'U'};
inline constexpr std::uint16_t kFragmentVersion = 1;
inline constexpr std::size_t kFragmentHeaderBytes = 28;
// The largest UDP payload over IPv4 (65535 − 20 IP − 8 UDP header bytes).
inline constexpr std::size_t kMaxDatagramBytes = 65507;
// Loopback carries datagrams this large in one piece; on a LAN, 1400 avoids IP fragmentation.
inline constexpr std::size_t kDefaultDatagramBytes = 60000;

// One datagram's fragment; `payload` points into the datagram.
struct UdpFragment {
  std::uint32_t scan_id = 0;      // the sender's numbering of its frames (wraps)
  std::uint32_t index = 0;        // 0 … count − 1
  std::uint32_t count = 0;        // fragments of this frame
  std::uint32_t frame_bytes = 0;  // the whole frame's length, header included
  std::uint32_t offset = 0;       // where the payload sits in the frame
  std::span<const std::uint8_t> payload;
};

// Why a datagram is not a fragment: garbage (no magic), bad_version, oversized (a frame
// beyond the limit), malformed (fields that contradict each other).
struct FragmentProblem {
  FrameRejection reason;
  std::string message;
};

// Cuts `frame` into datagrams of at most `datagram_bytes` (header included; more than the
// header, at most kMaxDatagramBytes), fragments in order.
std::vector<std::vector<std::uint8_t>> fragment_frame(std::span<const std::uint8_t> frame,
                                                      std::uint32_t scan_id,
                                                      std::size_t datagram_bytes);

// Reads one datagram. A frame longer than kFrameHeaderBytes + `max_body_bytes` is oversized.
std::variant<UdpFragment, FragmentProblem> parse_fragment(std::span<const std::uint8_t> datagram,
                                                          std::uint32_t max_body_bytes);

}  // namespace echoslice::io
