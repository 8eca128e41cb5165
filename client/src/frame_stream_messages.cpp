// The raw frame stream's headers, decoded field by field at the offsets of docs/protocol.md's
// tables (LittleEndianReader); reserved bytes are skipped unread, as the document asks.

#include "echoslice/client/frame_stream_messages.hpp"

#include <cstring>

#include <fmt/format.h>

#include "echoslice/io/core/little_endian.hpp"

namespace echoslice::client {

namespace {

ClientError error(Errc code, std::string message) { return {make_error_code(code), message}; }

bool known_format(std::uint8_t code) {
  return code == static_cast<std::uint8_t>(PixelFormat::Jpeg) ||
         code == static_cast<std::uint8_t>(PixelFormat::Rgba8);
}

ClientError unknown_format(std::uint8_t code) {
  return error(Errc::unknown_format, fmt::format("pixel format {} (known: 1 JPEG, 2 RGBA8)", code));
}

// Past the 8-byte start, which decode_message_start checked.
io::LittleEndianReader after_start(std::span<const std::uint8_t> bytes, std::size_t header_bytes) {
  ECHOSLICE_ASSERT(bytes.size() >= header_bytes,
                   "a frame stream header decoded from too few bytes");
  io::LittleEndianReader reader(bytes.first(header_bytes));
  const bool skipped = reader.skip(kMessageStartBytes);
  ECHOSLICE_ASSERT(skipped, "every header holds the 8-byte start");
  return reader;
}

}  // namespace

const char* to_string(PixelFormat format) { return format == PixelFormat::Jpeg ? "JPEG" : "RGBA8"; }

Result<MessageStart> decode_message_start(std::span<const std::uint8_t> bytes) {
  ECHOSLICE_ASSERT(bytes.size() >= kMessageStartBytes, "a message start needs 8 bytes");
  MessageStart start;
  if (std::memcmp(bytes.data(), "ESLH", 4) == 0) {
    start = {MessageKind::Hello, kHelloHeaderBytes};
  } else if (std::memcmp(bytes.data(), "ESLF", 4) == 0) {
    start = {MessageKind::Frame, kFrameHeaderBytes};
  } else if (std::memcmp(bytes.data(), "ESLE", 4) == 0) {
    start = {MessageKind::Error, kErrorHeaderBytes};
  } else {
    return error(Errc::bad_magic,
                 fmt::format("the message starts {:02x} {:02x} {:02x} {:02x} (the server's "
                             "messages start \"ESLH\", \"ESLF\" or \"ESLE\")",
                             bytes[0], bytes[1], bytes[2], bytes[3]));
  }
  const char* magic = start.kind == MessageKind::Hello   ? "ESLH"
                      : start.kind == MessageKind::Frame ? "ESLF"
                                                         : "ESLE";
  if (const auto version = io::load_little<std::uint16_t>(bytes.data() + 4);
      version != kFrameStreamVersion) {
    return error(Errc::bad_version, fmt::format("{} version {} (this client knows {})", magic,
                                                version, kFrameStreamVersion));
  }
  if (const auto length = io::load_little<std::uint16_t>(bytes.data() + 6);
      length != start.header_bytes) {
    return error(Errc::bad_header_length,
                 fmt::format("{} header length {} (version {}'s is {})", magic, length,
                             kFrameStreamVersion, start.header_bytes));
  }
  return start;
}

Result<HelloHeader> decode_hello_header(std::span<const std::uint8_t> bytes) {
  io::LittleEndianReader reader = after_start(bytes, kHelloHeaderBytes);
  std::uint8_t format = 0;
  std::uint32_t text_bytes = 0;
  const bool read = reader.read(format) && reader.skip(3) && reader.read(text_bytes);
  ECHOSLICE_ASSERT(read && reader.remaining() == 0, "the hello's fields fill 16 bytes");
  if (!known_format(format)) return unknown_format(format);
  const HelloHeader header{static_cast<PixelFormat>(format), text_bytes};
  if (header.text_bytes > kMaxTextBytes) {
    return error(Errc::oversized, fmt::format("hello text of {} bytes (at most {})",
                                              header.text_bytes, kMaxTextBytes));
  }
  return header;
}

Result<std::uint32_t> decode_error_header(std::span<const std::uint8_t> bytes) {
  io::LittleEndianReader reader = after_start(bytes, kErrorHeaderBytes);
  std::uint32_t text_bytes = 0;
  const bool read = reader.read(text_bytes);
  ECHOSLICE_ASSERT(read && reader.remaining() == 0, "the error's fields fill 12 bytes");
  if (text_bytes > kMaxTextBytes) {
    return error(Errc::oversized,
                 fmt::format("error text of {} bytes (at most {})", text_bytes, kMaxTextBytes));
  }
  return text_bytes;
}

Result<FrameHeader> decode_frame_header(std::span<const std::uint8_t> bytes) {
  io::LittleEndianReader reader = after_start(bytes, kFrameHeaderBytes);
  FrameHeader h;
  std::uint8_t format = 0;
  const bool read = reader.read(h.number) && reader.read(h.width) && reader.read(h.height) &&
                    reader.read(format) && reader.skip(3) && reader.read(h.scans) &&
                    reader.read(h.oldest_scan_time_s) && reader.read(h.newest_scan_time_s) &&
                    reader.read(h.payload_bytes);
  ECHOSLICE_ASSERT(read && reader.remaining() == 0, "the frame header's fields fill 56 bytes");
  if (!known_format(format)) return unknown_format(format);
  h.format = static_cast<PixelFormat>(format);
  return h;
}

Status check_payload(const FrameHeader& h, std::uint64_t max_payload_bytes) {
  if (h.payload_bytes > max_payload_bytes) {
    return error(Errc::oversized, fmt::format("frame {}: a payload of {} bytes (this reader takes "
                                              "at most {})",
                                              h.number, h.payload_bytes, max_payload_bytes));
  }
  if (h.format == PixelFormat::Rgba8 &&
      h.payload_bytes != std::uint64_t{h.width} * std::uint64_t{h.height} * 4) {
    return error(Errc::malformed,
                 fmt::format("frame {}: an RGBA8 payload of {} bytes for {}×{} pixels (must be "
                             "width·height·4 = {})",
                             h.number, h.payload_bytes, h.width, h.height,
                             std::uint64_t{h.width} * std::uint64_t{h.height} * 4));
  }
  return Success{};
}

std::array<std::uint8_t, kCommandBytes> encode_format_command(PixelFormat format) {
  std::array<std::uint8_t, kCommandBytes> bytes{};
  std::memcpy(bytes.data(), "ESLC", 4);
  io::store_little<std::uint16_t>(bytes.data() + 4, kFrameStreamVersion);
  bytes[6] = static_cast<std::uint8_t>(format);  // 7: reserved, zero
  return bytes;
}

}  // namespace echoslice::client
