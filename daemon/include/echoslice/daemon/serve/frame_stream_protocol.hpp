#pragma once
// The raw TCP frame stream's messages (docs/protocol.md, "Raw frame stream"): little-endian,
// fixed headers. The server writes a hello (or, refusing, an error) on connect, then a frame
// header and its payload per frame; a client may send a command choosing the pixel format.
// Encoders for the server, decoders for native clients and the benchmark.

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace echoslice::daemon {

enum class FramePixelFormat : std::uint8_t {
  Jpeg = 1,   // a baseline JPEG file (RGB)
  Rgba8 = 2,  // width·height·4 bytes, row 0 at the top, tightly packed
};

std::optional<FramePixelFormat> parse_frame_pixel_format(std::string_view name);  // "jpeg", "rgba"
const char* to_string(FramePixelFormat format);

inline constexpr std::uint16_t kFrameStreamVersion = 1;
inline constexpr std::size_t kHelloHeaderBytes = 16;
inline constexpr std::size_t kErrorHeaderBytes = 12;
inline constexpr std::size_t kFrameHeaderBytes = 56;
inline constexpr std::size_t kCommandBytes = 8;
inline constexpr std::uint32_t kMaxMessageTextBytes = 4096;

struct StreamFrameHeader {
  std::uint64_t number = 0;
  std::uint32_t width = 0;
  std::uint32_t height = 0;
  FramePixelFormat format = FramePixelFormat::Jpeg;
  std::uint32_t scans = 0;
  double oldest_scan_time_s = 0.0;
  double newest_scan_time_s = 0.0;
  std::uint64_t payload_bytes = 0;
  // The frame-time budget's level (frame_quality.hpp; 0: exactly the configured image) and
  // whether the frame refines a still scene (offsets 25 and 26, zero before issue 24).
  std::uint8_t quality_level = 0;
  bool refining = false;
};

// "ESLH": the connection's default format and a line of text naming the server.
std::string encode_hello(FramePixelFormat format, std::string_view text);
// "ESLE": why the server closes the connection (too many clients, a bad command).
std::string encode_error(std::string_view text);
// "ESLF" header; the payload follows it.
std::array<std::uint8_t, kFrameHeaderBytes> encode_frame_header(const StreamFrameHeader& header);
// "ESLC": a client asks for frames in `format` from now on.
std::array<std::uint8_t, kCommandBytes> encode_command(FramePixelFormat format);

// The decoders say what is wrong in `error` and return nothing for bytes that are not the
// message they expect (wrong magic, version, length or format).
std::optional<StreamFrameHeader> decode_frame_header(const std::uint8_t* bytes, std::string& error);
std::optional<FramePixelFormat> decode_command(const std::uint8_t* bytes, std::string& error);

}  // namespace echoslice::daemon
