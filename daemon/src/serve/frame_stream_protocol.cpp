#include "echoslice/daemon/serve/frame_stream_protocol.hpp"

#include <cstring>

#include <fmt/format.h>

#include "echoslice/io/core/little_endian.hpp"

namespace echoslice::daemon {

namespace {

bool valid_format(std::uint8_t code) {
  return code == static_cast<std::uint8_t>(FramePixelFormat::Jpeg) ||
         code == static_cast<std::uint8_t>(FramePixelFormat::Rgba8);
}

std::string with_text(const char* magic, std::size_t header_bytes, std::uint8_t format,
                      std::string_view text) {
  text = text.substr(0, kMaxMessageTextBytes);
  std::string message(header_bytes + text.size(), '\0');
  auto* at = reinterpret_cast<std::uint8_t*>(message.data());
  std::memcpy(at, magic, 4);
  io::store_little<std::uint16_t>(at + 4, kFrameStreamVersion);
  io::store_little<std::uint16_t>(at + 6, static_cast<std::uint16_t>(header_bytes));
  if (header_bytes == kHelloHeaderBytes) at[8] = format;  // 9–11 reserved, zero
  io::store_little<std::uint32_t>(at + header_bytes - 4, static_cast<std::uint32_t>(text.size()));
  std::memcpy(at + header_bytes, text.data(), text.size());
  return message;
}

}  // namespace

std::optional<FramePixelFormat> parse_frame_pixel_format(std::string_view name) {
  if (name == "jpeg") return FramePixelFormat::Jpeg;
  if (name == "rgba") return FramePixelFormat::Rgba8;
  return std::nullopt;
}

const char* to_string(FramePixelFormat format) {
  return format == FramePixelFormat::Jpeg ? "jpeg" : "rgba";
}

std::string encode_hello(FramePixelFormat format, std::string_view text) {
  return with_text("ESLH", kHelloHeaderBytes, static_cast<std::uint8_t>(format), text);
}

std::string encode_error(std::string_view text) {
  return with_text("ESLE", kErrorHeaderBytes, 0, text);
}

std::array<std::uint8_t, kFrameHeaderBytes> encode_frame_header(const StreamFrameHeader& h) {
  std::array<std::uint8_t, kFrameHeaderBytes> bytes{};
  std::uint8_t* at = bytes.data();
  std::memcpy(at, "ESLF", 4);
  io::store_little<std::uint16_t>(at + 4, kFrameStreamVersion);
  io::store_little<std::uint16_t>(at + 6, static_cast<std::uint16_t>(kFrameHeaderBytes));
  io::store_little<std::uint64_t>(at + 8, h.number);
  io::store_little<std::uint32_t>(at + 16, h.width);
  io::store_little<std::uint32_t>(at + 20, h.height);
  at[24] = static_cast<std::uint8_t>(h.format);
  at[25] = h.quality_level;
  at[26] = h.refining ? 1 : 0;  // 27 reserved, zero
  io::store_little<std::uint32_t>(at + 28, h.scans);
  io::store_little<double>(at + 32, h.oldest_scan_time_s);
  io::store_little<double>(at + 40, h.newest_scan_time_s);
  io::store_little<std::uint64_t>(at + 48, h.payload_bytes);
  return bytes;
}

std::array<std::uint8_t, kCommandBytes> encode_command(FramePixelFormat format) {
  std::array<std::uint8_t, kCommandBytes> bytes{};
  std::memcpy(bytes.data(), "ESLC", 4);
  io::store_little<std::uint16_t>(bytes.data() + 4, kFrameStreamVersion);
  bytes[6] = static_cast<std::uint8_t>(format);  // 7 reserved, zero
  return bytes;
}

std::optional<StreamFrameHeader> decode_frame_header(const std::uint8_t* at, std::string& error) {
  if (std::memcmp(at, "ESLF", 4) != 0) {
    error = "not a frame header (magic is not \"ESLF\")";
    return std::nullopt;
  }
  if (const auto version = io::load_little<std::uint16_t>(at + 4); version != kFrameStreamVersion) {
    error =
        fmt::format("frame header version {} (this reader knows {})", version, kFrameStreamVersion);
    return std::nullopt;
  }
  if (const auto length = io::load_little<std::uint16_t>(at + 6); length != kFrameHeaderBytes) {
    error = fmt::format("frame header length {} (must be {})", length, kFrameHeaderBytes);
    return std::nullopt;
  }
  if (!valid_format(at[24])) {
    error = fmt::format("pixel format {} (known: 1 JPEG, 2 RGBA8)", at[24]);
    return std::nullopt;
  }
  StreamFrameHeader h;
  h.number = io::load_little<std::uint64_t>(at + 8);
  h.width = io::load_little<std::uint32_t>(at + 16);
  h.height = io::load_little<std::uint32_t>(at + 20);
  h.format = static_cast<FramePixelFormat>(at[24]);
  h.quality_level = at[25];
  h.refining = (at[26] & 1) != 0;
  h.scans = io::load_little<std::uint32_t>(at + 28);
  h.oldest_scan_time_s = io::load_little<double>(at + 32);
  h.newest_scan_time_s = io::load_little<double>(at + 40);
  h.payload_bytes = io::load_little<std::uint64_t>(at + 48);
  return h;
}

std::optional<FramePixelFormat> decode_command(const std::uint8_t* at, std::string& error) {
  if (std::memcmp(at, "ESLC", 4) != 0) {
    error = fmt::format(
        "not a command: the first bytes are {:02x} {:02x} {:02x} {:02x} (a command "
        "starts \"ESLC\")",
        at[0], at[1], at[2], at[3]);
    return std::nullopt;
  }
  if (const auto version = io::load_little<std::uint16_t>(at + 4); version != kFrameStreamVersion) {
    error = fmt::format("command version {} (the server knows {})", version, kFrameStreamVersion);
    return std::nullopt;
  }
  if (!valid_format(at[6])) {
    error = fmt::format("pixel format {} (known: 1 JPEG, 2 RGBA8)", at[6]);
    return std::nullopt;
  }
  return static_cast<FramePixelFormat>(at[6]);
}

}  // namespace echoslice::daemon
