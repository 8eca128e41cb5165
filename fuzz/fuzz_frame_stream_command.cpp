// The raw frame stream's decoders (docs/protocol.md, "Raw frame stream") on arbitrary bytes:
// the input cut into 8-byte commands for decode_command and, the same bytes again, into
// 56-byte frame headers for decode_frame_header, each chunk in an allocation of its own size
// so that a read past it is caught. Each decoder must agree with the document's layout (read
// here, from its tables), name the problem whenever it refuses, and give a format that is one
// of the two. The input is also the text of a hello and an error, checked against their
// layout. A broken rule traps with a line saying which.

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>
#include <string_view>
#include <vector>

#include "echoslice/daemon/serve/frame_stream_protocol.hpp"

namespace {

using echoslice::daemon::FramePixelFormat;

void check(bool ok, const char* what) {
  if (ok) return;
  std::fprintf(stderr, "fuzz_frame_stream_command: broken: %s\n", what);
  __builtin_trap();
}

std::uint64_t le(const std::uint8_t* at, std::size_t bytes) {
  std::uint64_t value = 0;
  for (std::size_t i = 0; i < bytes; ++i) value |= std::uint64_t{at[i]} << (8 * i);
  return value;
}

bool known_format(FramePixelFormat format) {
  return format == FramePixelFormat::Jpeg || format == FramePixelFormat::Rgba8;
}

void check_format(FramePixelFormat format, std::uint8_t code) {
  check(known_format(format), "a decoded format is JPEG or RGBA8");
  check(static_cast<std::uint8_t>(format) == code, "the format is the byte the document places");
  const auto named = echoslice::daemon::parse_frame_pixel_format(to_string(format));
  check(named && *named == format, "a format's name parses back to it");
}

// Command: "ESLC", u16 version 1, u8 format (1 JPEG, 2 RGBA8), one zero byte.
void command(const std::uint8_t* bytes) {
  const std::vector<std::uint8_t> chunk(bytes, bytes + echoslice::daemon::kCommandBytes);
  std::string error;
  const auto format = echoslice::daemon::decode_command(chunk.data(), error);
  const bool valid = std::memcmp(bytes, "ESLC", 4) == 0 && le(bytes + 4, 2) == 1 &&
                     (bytes[6] == 1 || bytes[6] == 2);
  check(format.has_value() == valid, "decode_command takes exactly the documented commands");
  if (!format) {
    check(!error.empty(), "a refused command says why");
    return;
  }
  check_format(*format, bytes[6]);
  const auto encoded = echoslice::daemon::encode_command(*format);
  check(std::equal(encoded.begin(), encoded.begin() + 7, bytes),
        "a command encodes back to the bytes it was decoded from");
}

// Frame header: "ESLF", u16 version 1, u16 header length 56, u64 number, u32 width, u32
// height, u8 format, 3 zero bytes, u32 scans, f64 oldest, f64 newest, u64 payload length.
void frame_header(const std::uint8_t* bytes) {
  const std::vector<std::uint8_t> chunk(bytes, bytes + echoslice::daemon::kFrameHeaderBytes);
  std::string error;
  const auto header = echoslice::daemon::decode_frame_header(chunk.data(), error);
  const bool valid = std::memcmp(bytes, "ESLF", 4) == 0 && le(bytes + 4, 2) == 1 &&
                     le(bytes + 6, 2) == 56 && (bytes[24] == 1 || bytes[24] == 2);
  check(header.has_value() == valid, "decode_frame_header takes exactly the documented headers");
  if (!header) {
    check(!error.empty(), "a refused frame header says why");
    return;
  }
  check_format(header->format, bytes[24]);
  check(header->number == le(bytes + 8, 8) && header->width == le(bytes + 16, 4) &&
            header->height == le(bytes + 20, 4) && header->scans == le(bytes + 28, 4) &&
            header->payload_bytes == le(bytes + 48, 8),
        "a frame header's integers are where the document places them");
  std::uint64_t oldest = 0;
  std::uint64_t newest = 0;
  std::memcpy(&oldest, &header->oldest_scan_time_s, 8);
  std::memcpy(&newest, &header->newest_scan_time_s, 8);
  check(oldest == le(bytes + 32, 8) && newest == le(bytes + 40, 8),
        "a frame header's times are the float64 bits the document places");
  check(header->quality_level == bytes[25] && header->refining == ((bytes[26] & 1) != 0),
        "a frame header's quality level is byte 25 and its refining flag bit 0 of byte 26");
  const auto encoded = echoslice::daemon::encode_frame_header(*header);
  check(std::equal(encoded.begin(), encoded.begin() + 26, bytes) &&
            std::equal(encoded.begin() + 28, encoded.end(), bytes + 28),
        "a frame header encodes back to the bytes it was decoded from");
  check(encoded[26] == (bytes[26] & 1) && encoded[27] == 0,
        "an encoded frame header's reserved bits are zero");
}

// Hello ("ESLH", 16-byte header, format at 8) and error ("ESLE", 12 bytes): u32 text length
// N ≤ 4096 just before the text, which is the given text cut to 4096 bytes.
void with_text(const std::string& message, const char* magic, std::size_t header_bytes,
               std::string_view text) {
  const auto* at = reinterpret_cast<const std::uint8_t*>(message.data());
  const std::size_t n = std::min<std::size_t>(text.size(), echoslice::daemon::kMaxMessageTextBytes);
  check(message.size() == header_bytes + n, "a message is its header and its text");
  check(std::memcmp(at, magic, 4) == 0 && le(at + 4, 2) == 1 && le(at + 6, 2) == header_bytes,
        "a message starts with its magic, version 1 and its header length");
  check(le(at + header_bytes - 4, 4) == n, "a message's text length precedes its text");
  check(message.compare(header_bytes, n, text.substr(0, n)) == 0, "a message's text is the text");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace echoslice::daemon;
  for (std::size_t at = 0; size - at >= kCommandBytes; at += kCommandBytes) command(data + at);
  for (std::size_t at = 0; size - at >= kFrameHeaderBytes; at += kFrameHeaderBytes) {
    frame_header(data + at);
  }
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const auto format = size % 2 ? FramePixelFormat::Rgba8 : FramePixelFormat::Jpeg;
  const std::string hello = encode_hello(format, text);
  with_text(hello, "ESLH", kHelloHeaderBytes, text);
  check(hello.size() >= kHelloHeaderBytes &&
            static_cast<std::uint8_t>(hello[8]) == static_cast<std::uint8_t>(format) &&
            hello[9] == 0 && hello[10] == 0 && hello[11] == 0,
        "a hello carries its format, then three zero bytes");
  with_text(encode_error(text), "ESLE", kErrorHeaderBytes, text);
  return 0;
}
