#pragma once
// The raw frame stream's messages as docs/protocol.md ("Raw frame stream") lays them out:
// little-endian, a common 8-byte start (magic, version, header length), fixed headers per
// version. Socket-free: FrameStreamReader reads with these; a program may decode bytes it
// got some other way.

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>

#include "echoslice/client/client_result.hpp"

namespace echoslice::client {

enum class PixelFormat : std::uint8_t {
  Jpeg = 1,   // a baseline JPEG file (RGB)
  Rgba8 = 2,  // width·height·4 bytes, row 0 at the top, tightly packed
};
const char* to_string(PixelFormat format);  // "JPEG", "RGBA8"

inline constexpr std::uint16_t kFrameStreamVersion = 1;
inline constexpr std::size_t kMessageStartBytes = 8;  // magic, version, header length
inline constexpr std::size_t kHelloHeaderBytes = 16;
inline constexpr std::size_t kFrameHeaderBytes = 56;
inline constexpr std::size_t kErrorHeaderBytes = 12;
inline constexpr std::size_t kCommandBytes = 8;
inline constexpr std::uint32_t kMaxTextBytes = 4096;  // a hello's or an error's text

enum class MessageKind { Hello, Frame, Error };  // "ESLH", "ESLF", "ESLE"

struct MessageStart {
  MessageKind kind = MessageKind::Frame;
  std::size_t header_bytes = 0;  // the whole fixed header, the start included
};

// The hello's header: the connection's format and the length of the text after it.
struct HelloHeader {
  PixelFormat format = PixelFormat::Jpeg;
  std::uint32_t text_bytes = 0;
};

struct Hello {
  PixelFormat format = PixelFormat::Jpeg;  // frames come in this until the client asks
  std::string text;                        // "echosliced frame stream"
};

struct FrameHeader {
  std::uint64_t number = 0;  // 1, 2, … in rendering order
  std::uint32_t width = 0;
  std::uint32_t height = 0;
  PixelFormat format = PixelFormat::Jpeg;
  std::uint32_t scans = 0;  // live scans in the store when it was rendered
  double oldest_scan_time_s = 0.0;
  double newest_scan_time_s = 0.0;
  std::uint64_t payload_bytes = 0;
};

// The decoders take at least the bytes their message needs (kMessageStartBytes, the header
// length) and say in the error what was wrong and what is accepted; the reader adds where.

// Magic, version and header length, checked against version 1's lengths.
Result<MessageStart> decode_message_start(std::span<const std::uint8_t> bytes);
Result<HelloHeader> decode_hello_header(std::span<const std::uint8_t> bytes);
// The length of the error's text.
Result<std::uint32_t> decode_error_header(std::span<const std::uint8_t> bytes);
Result<FrameHeader> decode_frame_header(std::span<const std::uint8_t> bytes);
// A payload the header may announce: at most `max_payload_bytes`, and RGBA8's exactly
// width·height·4.
Status check_payload(const FrameHeader& header, std::uint64_t max_payload_bytes);

// "ESLC": frames from now on in `format`.
std::array<std::uint8_t, kCommandBytes> encode_format_command(PixelFormat format);

}  // namespace echoslice::client
