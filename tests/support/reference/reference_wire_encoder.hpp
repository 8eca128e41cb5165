#pragma once
// A reference encoder of scan frames and UDP fragments, written from docs/protocol.md's tables
// alone ("Frame", "Scan body (kind 1, version 1)", "Scan body (kind 1, version 2): the
// metadata block", "UDP"), independently of io/wire_protocol
// and io/udp_fragments: the conformance tests check the project's decoder against it, so it
// must not share a line with the project's encoder. It takes plain field values, not an
// io::Scan, so that it can write what a correct sender never would (undocumented codes, a
// non-zero reserved field, odd extents, a wrong payload size).

#include <algorithm>
#include <array>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <stdexcept>
#include <utility>
#include <variant>
#include <vector>

#include <zlib.h>

namespace echoslice::testing {

// Appends integers and reals little-endian, whatever the host's byte order.
class LittleEndianWriter {
 public:
  void u8(std::uint8_t value) { bytes_.push_back(value); }
  void u16(std::uint16_t value) { put(value, 2); }
  void u32(std::uint32_t value) { put(value, 4); }
  void u64(std::uint64_t value) { put(value, 8); }
  void f32(float value) { put(std::bit_cast<std::uint32_t>(value), 4); }
  void f64(double value) { put(std::bit_cast<std::uint64_t>(value), 8); }
  void bytes(std::span<const std::uint8_t> data) {
    bytes_.insert(bytes_.end(), data.begin(), data.end());
  }

  const std::vector<std::uint8_t>& data() const& { return bytes_; }
  std::vector<std::uint8_t> data() && { return std::move(bytes_); }

 private:
  void put(std::uint64_t value, int size) {
    for (int i = 0; i < size; ++i) bytes_.push_back(static_cast<std::uint8_t>(value >> (8 * i)));
  }

  std::vector<std::uint8_t> bytes_;
};

// The body's Cartesian block: spacing x, y; origin x, y (f64 metres).
struct ReferenceCartesian {
  std::array<double, 2> spacing_m{1.0, 1.0};
  std::array<double, 2> origin_m{0.0, 0.0};
};

// The body's fan block: angle start, stop (f64 degrees), range start, stop (f64 metres),
// B (u32) = beam_angles_deg.size(), then B f64 degrees.
struct ReferenceFan {
  double angle_start_deg = -45.0;
  double angle_stop_deg = 45.0;
  double range_start_m = 0.0;
  double range_stop_m = 10.0;
  std::vector<double> beam_angles_deg;
};

// One entry of the metadata block: tag u16, value length u32, the value. `length` none: the
// value's size, as a correct sender writes it.
struct ReferenceMetadataEntry {
  std::uint16_t tag = 0;
  std::vector<std::uint8_t> value;
  std::optional<std::uint32_t> length;
};

// The version-2 body's last part: block version u16, entry count u16 (none: the entries'
// number), the entries, then `trailing` bytes a correct sender never writes.
struct ReferenceMetadataBlock {
  std::uint16_t version = 1;
  std::optional<std::uint16_t> count;
  std::vector<ReferenceMetadataEntry> entries;
  std::vector<std::uint8_t> trailing;
};

// Tag 1, modality u8: 0 unknown, 1 sonar, 2 ultrasound, 3 other.
inline ReferenceMetadataEntry reference_modality_entry(std::uint8_t code) {
  return {1, {code}, std::nullopt};
}

// Tag 2, dB scale: quantity u8 (0 amplitude, 1 Sv, 2 TS), 7 reserved bytes, f64 dB at
// intensity 0, f64 dB at intensity 1.
inline ReferenceMetadataEntry reference_db_scale_entry(std::uint8_t quantity, double at_zero_db,
                                                       double at_one_db,
                                                       std::uint8_t reserved_byte = 0) {
  LittleEndianWriter w;
  w.u8(quantity);
  for (int i = 0; i < 7; ++i) w.u8(reserved_byte);
  w.f64(at_zero_db);
  w.f64(at_one_db);
  return {2, std::move(w).data(), std::nullopt};
}

// Tag 3, the bottom: one f32 per column, the range in metres, NaN for none.
inline ReferenceMetadataEntry reference_bottom_entry(const std::vector<float>& ranges) {
  LittleEndianWriter w;
  for (const float range : ranges) w.f32(range);
  return {3, std::move(w).data(), std::nullopt};
}

// Every field of a scan body, as it goes on the wire.
struct ReferenceScanFields {
  std::uint64_t sequence = 0;
  double timestamp_s = 0.0;
  // Row-major: element k is row k / 4, column k % 4 of M, p_world = M · p_image.
  std::array<double, 16> pose_row_major{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  std::uint8_t pixel_format_code = 0;  // documented: 0 u8, 1 u16, 2 f32
  // Documented: 0 Cartesian, 1 fan. None: the code of the block in `geometry`.
  std::optional<std::uint8_t> geometry_code;
  std::uint16_t reserved = 0;
  std::uint32_t width = 0;
  std::uint32_t height = 0;
  std::array<std::uint32_t, 4> valid_extent{0, 0, 0, 0};  // x, y, width, height
  std::variant<ReferenceCartesian, ReferenceFan> geometry;
  // None: pixels.size(), as a correct sender writes it.
  std::optional<std::uint64_t> payload_size;
  std::vector<std::uint8_t> pixels;  // row-major, row 0 first, little-endian already
  // None: a version-1 body, which ends with the pixels. A block: a version-2 body.
  std::optional<ReferenceMetadataBlock> metadata;
};

inline std::vector<std::uint8_t> reference_scan_body(const ReferenceScanFields& fields) {
  LittleEndianWriter w;
  w.u64(fields.sequence);
  w.f64(fields.timestamp_s);
  for (double element : fields.pose_row_major) w.f64(element);
  w.u8(fields.pixel_format_code);
  w.u8(fields.geometry_code.value_or(fields.geometry.index() == 0 ? 0 : 1));
  w.u16(fields.reserved);
  w.u32(fields.width);
  w.u32(fields.height);
  for (std::uint32_t value : fields.valid_extent) w.u32(value);
  if (const auto* cartesian = std::get_if<ReferenceCartesian>(&fields.geometry)) {
    w.f64(cartesian->spacing_m[0]);
    w.f64(cartesian->spacing_m[1]);
    w.f64(cartesian->origin_m[0]);
    w.f64(cartesian->origin_m[1]);
  } else {
    const auto& fan = std::get<ReferenceFan>(fields.geometry);
    w.f64(fan.angle_start_deg);
    w.f64(fan.angle_stop_deg);
    w.f64(fan.range_start_m);
    w.f64(fan.range_stop_m);
    w.u32(static_cast<std::uint32_t>(fan.beam_angles_deg.size()));
    for (double angle : fan.beam_angles_deg) w.f64(angle);
  }
  w.u64(fields.payload_size.value_or(fields.pixels.size()));
  w.bytes(fields.pixels);
  if (fields.metadata) {
    const ReferenceMetadataBlock& block = *fields.metadata;
    w.u16(block.version);
    w.u16(block.count.value_or(static_cast<std::uint16_t>(block.entries.size())));
    for (const ReferenceMetadataEntry& entry : block.entries) {
      w.u16(entry.tag);
      w.u32(entry.length.value_or(static_cast<std::uint32_t>(entry.value.size())));
      w.bytes(entry.value);
    }
    w.bytes(block.trailing);
  }
  return std::move(w).data();
}

// The frame around a body: magic ESLC, version u16, kind u16, body length u32, CRC-32 (zlib's
// crc32) u32, then the body.
inline std::vector<std::uint8_t> reference_frame(std::span<const std::uint8_t> body,
                                                 std::uint16_t kind = 1,
                                                 std::uint16_t version = 1) {
  LittleEndianWriter w;
  w.bytes(std::array<std::uint8_t, 4>{0x45, 0x53, 0x4C, 0x43});
  w.u16(version);
  w.u16(kind);
  w.u32(static_cast<std::uint32_t>(body.size()));
  w.u32(static_cast<std::uint32_t>(
      crc32(crc32(0L, Z_NULL, 0), body.data(), static_cast<uInt>(body.size()))));
  w.bytes(body);
  return std::move(w).data();
}

// Version 2 when the fields carry a metadata block, else version 1.
inline std::vector<std::uint8_t> reference_scan_frame(const ReferenceScanFields& fields) {
  return reference_frame(reference_scan_body(fields), 1, fields.metadata ? 2 : 1);
}

inline constexpr std::size_t kReferenceFragmentHeaderBytes = 28;

// One datagram: magic ESLU, version u16 1, reserved u16 0, scan id, index, count, frame length,
// fragment offset (u32 each), then the slice. Any values: a test may write fragments that lie.
inline std::vector<std::uint8_t> reference_fragment(std::uint32_t scan_id, std::uint32_t index,
                                                    std::uint32_t count, std::uint32_t frame_bytes,
                                                    std::uint32_t offset,
                                                    std::span<const std::uint8_t> slice) {
  LittleEndianWriter w;
  w.bytes(std::array<std::uint8_t, 4>{0x45, 0x53, 0x4C, 0x55});
  w.u16(1);
  w.u16(0);
  w.u32(scan_id);
  w.u32(index);
  w.u32(count);
  w.u32(frame_bytes);
  w.u32(offset);
  w.bytes(slice);
  return std::move(w).data();
}

// Cuts a frame into datagrams of at most `datagram_bytes` (header included); the slices tile
// the frame in index order.
inline std::vector<std::vector<std::uint8_t>> reference_fragments(
    std::span<const std::uint8_t> frame, std::uint32_t scan_id, std::size_t datagram_bytes) {
  if (datagram_bytes <= kReferenceFragmentHeaderBytes || frame.empty()) {
    throw std::invalid_argument("reference_fragments: a slice needs at least one byte");
  }
  const std::size_t slice_bytes = datagram_bytes - kReferenceFragmentHeaderBytes;
  const std::size_t count = (frame.size() + slice_bytes - 1) / slice_bytes;
  std::vector<std::vector<std::uint8_t>> datagrams;
  for (std::size_t index = 0; index < count; ++index) {
    const std::size_t offset = index * slice_bytes;
    datagrams.push_back(reference_fragment(
        scan_id, static_cast<std::uint32_t>(index), static_cast<std::uint32_t>(count),
        static_cast<std::uint32_t>(frame.size()), static_cast<std::uint32_t>(offset),
        frame.subspan(offset, std::min(slice_bytes, frame.size() - offset))));
  }
  return datagrams;
}

}  // namespace echoslice::testing
