#include "echoslice/io/wire/wire_protocol.hpp"

#include <algorithm>
#include <utility>

#include <fmt/format.h>
#include <zlib.h>

#include "echoslice/io/core/assert.hpp"
#include "echoslice/io/core/little_endian.hpp"
#include "metadata_block.hpp"

namespace echoslice::io {

namespace {

std::uint32_t crc_of(const std::uint8_t* data, std::size_t size) {
  uLong crc = crc32(0L, Z_NULL, 0);
  // zlib takes uInt lengths: feed large bodies in pieces.
  while (size > 0) {
    const auto piece = static_cast<uInt>(std::min<std::size_t>(size, 1u << 30));
    crc = crc32(crc, data, piece);
    data += piece;
    size -= piece;
  }
  return static_cast<std::uint32_t>(crc);
}

}  // namespace

std::uint8_t wire_pixel_format(PixelFormat format) {
  switch (format) {
    case PixelFormat::U8:
      return kWireU8;
    case PixelFormat::U16:
      return kWireU16;
    case PixelFormat::F32:
      return kWireF32;
  }
  return 0xff;  // not a documented code: the receiver rejects the frame as malformed
}

std::optional<PixelFormat> pixel_format_from_wire(std::uint8_t code) {
  switch (code) {
    case kWireU8:
      return PixelFormat::U8;
    case kWireU16:
      return PixelFormat::U16;
    case kWireF32:
      return PixelFormat::F32;
    default:
      return std::nullopt;
  }
}

const char* to_string(FrameRejection reason) {
  switch (reason) {
    case FrameRejection::Garbage:
      return "garbage";
    case FrameRejection::BadVersion:
      return "bad_version";
    case FrameRejection::UnknownKind:
      return "unknown_kind";
    case FrameRejection::Oversized:
      return "oversized";
    case FrameRejection::BadChecksum:
      return "bad_checksum";
    case FrameRejection::Malformed:
      return "malformed";
    case FrameRejection::InvalidScan:
      return "invalid_scan";
    case FrameRejection::Truncated:
      return "truncated";
    case FrameRejection::FragmentLost:
      return "fragment_lost";
    case FrameRejection::Unreadable:
      return "unreadable";
  }
  return "unknown";
}

std::vector<std::uint8_t> encode_scan(const Scan& scan) {
  std::vector<std::uint8_t> body;
  append_little<std::uint64_t>(body, scan.sequence);
  append_little<double>(body, scan.timestamp_s);
  for (int i = 0; i < 16; ++i) append_little<double>(body, pose_element(scan.pose, i));
  append_little<std::uint8_t>(body, wire_pixel_format(scan.pixel_format));
  const bool fan = std::holds_alternative<FanGeometry>(scan.geometry);
  append_little<std::uint8_t>(body, fan ? kWireFan : kWireCartesian);
  append_little<std::uint16_t>(body, 0);
  append_little<std::uint32_t>(body, scan.width);
  append_little<std::uint32_t>(body, scan.height);
  const PixelRect valid = scan.valid_extent.value_or(PixelRect{});
  append_little<std::uint32_t>(body, valid.x);
  append_little<std::uint32_t>(body, valid.y);
  append_little<std::uint32_t>(body, valid.width);
  append_little<std::uint32_t>(body, valid.height);
  if (fan) {
    const auto& f = std::get<FanGeometry>(scan.geometry);
    append_little<double>(body, f.angle_start_deg);
    append_little<double>(body, f.angle_stop_deg);
    append_little<double>(body, f.range_start_m);
    append_little<double>(body, f.range_stop_m);
    append_little<std::uint32_t>(body, static_cast<std::uint32_t>(f.beam_angles_deg.size()));
    for (double a : f.beam_angles_deg) append_little<double>(body, a);
  } else {
    const auto& c = std::get<CartesianGeometry>(scan.geometry);
    append_little<double>(body, c.spacing_m[0]);
    append_little<double>(body, c.spacing_m[1]);
    append_little<double>(body, c.origin_m[0]);
    append_little<double>(body, c.origin_m[1]);
  }
  append_little<std::uint64_t>(body, scan.pixels.size());
  body.insert(body.end(), scan.pixels.begin(), scan.pixels.end());
  detail::append_metadata_block(body, {scan.metadata, scan.bottom_range_m});

  std::vector<std::uint8_t> frame;
  for (std::uint8_t b : kFrameMagic) append_little<std::uint8_t>(frame, b);
  append_little<std::uint16_t>(frame, kProtocolVersion);
  append_little<std::uint16_t>(frame, kScanFrameKind);
  ECHOSLICE_ASSERT(body.size() <= 0xffffffffu, "a frame body fits its u32 length");
  append_little<std::uint32_t>(frame, static_cast<std::uint32_t>(body.size()));
  append_little<std::uint32_t>(frame, crc_of(body.data(), body.size()));
  frame.insert(frame.end(), body.begin(), body.end());
  return frame;
}

FrameDecoder::FrameDecoder(DecoderLimits limits) : limits_(limits) {}

void FrameDecoder::feed(std::span<const std::uint8_t> bytes) {
  buffer_.insert(buffer_.end(), bytes.begin(), bytes.end());
}

void FrameDecoder::drop(std::size_t count) {
  buffer_.erase(buffer_.begin(), buffer_.begin() + static_cast<std::ptrdiff_t>(count));
  consumed_ += count;
}

std::optional<DecodeEvent> FrameDecoder::next() {
  // Not at a magic: everything up to the next possible start of one is garbage.
  const auto magic_at = [&](std::size_t from) {
    for (std::size_t i = from; i < buffer_.size(); ++i) {
      const std::size_t n = std::min<std::size_t>(4, buffer_.size() - i);
      if (std::equal(buffer_.begin() + static_cast<std::ptrdiff_t>(i),
                     buffer_.begin() + static_cast<std::ptrdiff_t>(i + n), kFrameMagic)) {
        return i;  // a whole magic, or the start of one at the buffer's end
      }
    }
    return buffer_.size();
  };
  if (buffer_.empty()) return std::nullopt;
  const std::size_t start = magic_at(0);
  if (start > 0) {
    if (garbage_bytes_ == 0) garbage_offset_ = consumed_;
    garbage_bytes_ += start;
    drop(start);
  }
  if (buffer_.size() < kFrameHeaderBytes) return std::nullopt;
  // A frame starts here: the garbage before it, if any, first.
  if (auto garbage = take_garbage()) return garbage;
  const std::uint16_t version = load_little<std::uint16_t>(buffer_.data() + 4);
  const std::uint16_t kind = load_little<std::uint16_t>(buffer_.data() + 6);
  const std::uint32_t length = load_little<std::uint32_t>(buffer_.data() + 8);
  if (length > limits_.max_body_bytes) {
    // The length cannot be trusted: skip the magic and look for the next frame.
    Rejected r{FrameRejection::Oversized,
               fmt::format("stream byte {}: frame body of {} bytes exceeds the limit of {} "
                           "(ingest.max_frame_bytes); resynchronising",
                           consumed_, length, limits_.max_body_bytes),
               consumed_, 4};
    drop(4);
    return r;
  }
  if (buffer_.size() < kFrameHeaderBytes + length) return std::nullopt;
  const std::uint64_t offset = consumed_;
  const std::size_t total = kFrameHeaderBytes + length;
  // A whole frame this decoder does not take: rejected, and skipped by its length.
  auto skip = [&](FrameRejection reason, const std::string& why) -> std::optional<DecodeEvent> {
    Rejected r{reason,
               fmt::format("stream byte {}: {}; frame of {} bytes skipped", offset, why, total),
               offset, total};
    drop(total);
    return r;
  };
  if (version != kProtocolVersion && version != kProtocolVersionWithoutMetadata) {
    return skip(FrameRejection::BadVersion,
                fmt::format("protocol version {} (this reads versions {} and {})", version,
                            kProtocolVersionWithoutMetadata, kProtocolVersion));
  }
  if (kind != kScanFrameKind) {
    return skip(FrameRejection::UnknownKind,
                fmt::format("frame kind {} (this reads {} = scan)", kind, kScanFrameKind));
  }
  const std::uint32_t expected = load_little<std::uint32_t>(buffer_.data() + 12);
  const std::uint32_t actual = crc_of(buffer_.data() + kFrameHeaderBytes, length);
  if (expected != actual) {
    return skip(FrameRejection::BadChecksum,
                fmt::format("body CRC-32 {:#010x}, the header says {:#010x}", actual, expected));
  }
  std::optional<DecodeEvent> event = decode_frame(length, version);
  drop(total);
  return event;
}

std::optional<DecodeEvent> FrameDecoder::decode_frame(std::size_t body_bytes,
                                                      std::uint16_t version) {
  const std::uint64_t offset = consumed_;
  const std::size_t total = kFrameHeaderBytes + body_bytes;
  const std::span<const std::uint8_t> body(buffer_.data() + kFrameHeaderBytes, body_bytes);
  LittleEndianReader in(body);
  auto malformed = [&](const std::string& what) -> DecodeEvent {
    return Rejected{FrameRejection::Malformed,
                    fmt::format("stream byte {}: scan frame: {}", offset, what), offset, total};
  };
  Scan scan;
  double pose[16];
  std::uint8_t format = 0, geometry = 0;
  std::uint16_t reserved = 0;
  PixelRect valid;
  if (!in.read(scan.sequence) || !in.read(scan.timestamp_s)) return malformed("cut short");
  for (double& v : pose) {
    if (!in.read(v)) return malformed("cut short in the pose");
  }
  for (int i = 0; i < 16; ++i) set_pose_element(scan.pose, i, pose[i]);
  if (!in.read(format) || !in.read(geometry) || !in.read(reserved) || !in.read(scan.width) ||
      !in.read(scan.height) || !in.read(valid.x) || !in.read(valid.y) || !in.read(valid.width) ||
      !in.read(valid.height)) {
    return malformed("cut short in the image description");
  }
  const std::optional<PixelFormat> pixel_format = pixel_format_from_wire(format);
  if (!pixel_format) {
    return malformed(fmt::format("pixel format {} (0 u8, 1 u16, 2 f32)", format));
  }
  scan.pixel_format = *pixel_format;
  if (reserved != 0) {
    return malformed(
        fmt::format("reserved field {:#06x} after the geometry byte (must be 0)", reserved));
  }
  // All four zero: the whole image. A rectangle needs both sides; one zero side is neither.
  const bool whole_image = valid.x == 0 && valid.y == 0 && valid.width == 0 && valid.height == 0;
  if (!whole_image && (valid.width == 0 || valid.height == 0)) {
    return malformed(
        fmt::format("valid extent {}×{} at ({}, {}): a rectangle needs a width and a "
                    "height of at least 1 (0×0 at (0, 0): the whole image)",
                    valid.width, valid.height, valid.x, valid.y));
  }
  if (!whole_image) scan.valid_extent = valid;
  if (geometry == kWireFan) {
    FanGeometry f;
    std::uint32_t beams = 0;
    if (!in.read(f.angle_start_deg) || !in.read(f.angle_stop_deg) || !in.read(f.range_start_m) ||
        !in.read(f.range_stop_m) || !in.read(beams)) {
      return malformed("cut short in the fan geometry");
    }
    if (beams > in.remaining() / sizeof(double)) {
      return malformed(fmt::format("{} beam angles, more than the body holds", beams));
    }
    f.beam_angles_deg.resize(beams);
    for (double& a : f.beam_angles_deg) in.read(a);
    scan.geometry = f;
  } else if (geometry == kWireCartesian) {
    CartesianGeometry c;
    if (!in.read(c.spacing_m[0]) || !in.read(c.spacing_m[1]) || !in.read(c.origin_m[0]) ||
        !in.read(c.origin_m[1])) {
      return malformed("cut short in the Cartesian geometry");
    }
    scan.geometry = c;
  } else {
    return malformed(fmt::format("geometry type {} (0 cartesian, 1 fan)", geometry));
  }
  std::uint64_t payload = 0;
  if (!in.read(payload)) return malformed("cut short before the payload size");
  // Version 1: the pixels end the body. Version 2: the metadata block follows them.
  const bool with_metadata = version != kProtocolVersionWithoutMetadata;
  if (with_metadata ? payload > in.remaining() : payload != in.remaining()) {
    return malformed(fmt::format("payload of {} bytes announced, {} follow{}", payload,
                                 in.remaining(),
                                 with_metadata ? ", the metadata block included" : ""));
  }
  const std::uint64_t expected =
      std::uint64_t{scan.width} * scan.height * bytes_per_pixel(scan.pixel_format);
  if (payload != expected) {
    return malformed(fmt::format("payload of {} bytes, {}×{} {} pixels need {}", payload,
                                 scan.width, scan.height, to_string(scan.pixel_format), expected));
  }
  const std::uint8_t* here = body.data() + in.offset();
  scan.pixels.assign(here, here + payload);
  if (with_metadata) {
    const std::size_t block_at = in.offset() + payload;
    Result<detail::MetadataBlock> block = detail::read_metadata_block(body.subspan(block_at));
    if (!block) {
      return malformed(fmt::format("body byte {}: {}", block_at, block.error().message));
    }
    scan.metadata = std::move(block->metadata);
    scan.bottom_range_m = std::move(block->bottom_range_m);
  }
  const std::vector<ScanProblem> problems = validate_scan(scan, limits_.scan);
  if (!problems.empty()) {
    return Rejected{FrameRejection::InvalidScan,
                    fmt::format("stream byte {}: scan {}: {} ({})", offset, scan.sequence,
                                problems.front().message, to_string(problems.front().code)),
                    offset, total};
  }
  return DecodedScan{std::move(scan), offset, total};
}

std::optional<Rejected> FrameDecoder::take_garbage() {
  if (garbage_bytes_ == 0) return std::nullopt;
  Rejected r{FrameRejection::Garbage,
             fmt::format("stream byte {}: {} bytes that are not a frame (no \"ESLC\" magic)",
                         garbage_offset_, garbage_bytes_),
             garbage_offset_, garbage_bytes_};
  garbage_bytes_ = 0;
  return r;
}

std::vector<Rejected> FrameDecoder::finish() {
  std::vector<Rejected> rejected;
  if (auto garbage = take_garbage()) rejected.push_back(*garbage);
  if (!buffer_.empty()) {
    rejected.push_back({FrameRejection::Truncated,
                        fmt::format("stream byte {}: the stream ended {} bytes into a frame",
                                    consumed_, buffer_.size()),
                        consumed_, buffer_.size()});
    drop(buffer_.size());
  }
  return rejected;
}

}  // namespace echoslice::io
