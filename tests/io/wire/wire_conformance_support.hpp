#pragma once
// What the wire conformance tests share: frames written with the reference encoder
// (reference/reference_wire_encoder.hpp, from docs/protocol.md's tables), decoded in pieces of
// several sizes, and every decoded field checked against what the reference wrote.

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <span>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "echoslice/io/core/scan.hpp"
#include "echoslice/io/wire/wire_protocol.hpp"
#include "reference/reference_wire_encoder.hpp"

namespace echoslice::io::conformance {

using testing::reference_scan_frame;
using testing::ReferenceCartesian;
using testing::ReferenceFan;
using testing::ReferenceScanFields;

// docs/protocol.md, Scan body: the pixel format byte.
inline constexpr std::uint8_t kCodeU8 = 0;
inline constexpr std::uint8_t kCodeU16 = 1;
inline constexpr std::uint8_t kCodeF32 = 2;

inline std::size_t documented_bytes_per_pixel(std::uint8_t code) {
  return code == kCodeU8 ? 1 : code == kCodeU16 ? 2 : 4;
}

inline PixelFormat documented_format(std::uint8_t code) {
  switch (code) {
    case kCodeU8:
      return PixelFormat::U8;
    case kCodeU16:
      return PixelFormat::U16;
    case kCodeF32:
      return PixelFormat::F32;
  }
  ADD_FAILURE() << "no documented pixel format has code " << int{code};
  return PixelFormat::U8;
}

inline std::uint64_t bits(double value) { return std::bit_cast<std::uint64_t>(value); }

// Distinct values per pixel, as wire bytes. u16 values have different high and low bytes and
// f32 values full mantissas and both signs, so a byte swapped or a value rounded shows.
inline std::vector<std::uint8_t> wire_pixels(std::uint8_t code, std::uint32_t width,
                                             std::uint32_t height, std::uint64_t salt) {
  testing::LittleEndianWriter w;
  const std::uint32_t count = width * height;
  for (std::uint32_t i = 0; i < count; ++i) {
    if (code == kCodeU8) {
      w.u8(static_cast<std::uint8_t>(i * 37u + 11u + salt));
    } else if (code == kCodeU16) {
      w.u16(static_cast<std::uint16_t>(i * 4099u + 0x1234u + salt));
    } else {
      const float magnitude = static_cast<float>(i) * 0.0123456789f + 1.0f / 3.0f;
      w.f32((i % 2 == 0 ? magnitude : -magnitude) + static_cast<float>(salt));
    }
  }
  return std::move(w).data();
}

// What a decoded Scan holds for wire pixels: the same values in the host's byte order.
inline std::vector<std::uint8_t> native_pixels(const std::vector<std::uint8_t>& wire,
                                               std::size_t bytes_per_pixel) {
  std::vector<std::uint8_t> native(wire.size());
  for (std::size_t at = 0; at + bytes_per_pixel <= wire.size(); at += bytes_per_pixel) {
    std::uint64_t value = 0;
    for (std::size_t b = 0; b < bytes_per_pixel; ++b) {
      value |= std::uint64_t{wire[at + b]} << (8 * b);
    }
    if (bytes_per_pixel == 1) {
      native[at] = static_cast<std::uint8_t>(value);
    } else if (bytes_per_pixel == 2) {
      const auto v = static_cast<std::uint16_t>(value);
      std::memcpy(native.data() + at, &v, 2);
    } else {
      const auto v = static_cast<std::uint32_t>(value);
      std::memcpy(native.data() + at, &v, 4);
    }
  }
  return native;
}

// A rigid pose, row-major: R = Rz(0.3)·Ry(−0.5)·Rx(0.7), whose nine elements all differ (so a
// transposed or shifted read shows), and a translation that differs per scan.
inline std::array<double, 16> rigid_pose_row_major(std::uint64_t n) {
  const double a = 0.3, b = -0.5, c = 0.7;
  const double rz[3][3] = {
      {std::cos(a), -std::sin(a), 0}, {std::sin(a), std::cos(a), 0}, {0, 0, 1}};
  const double ry[3][3] = {
      {std::cos(b), 0, std::sin(b)}, {0, 1, 0}, {-std::sin(b), 0, std::cos(b)}};
  const double rx[3][3] = {
      {1, 0, 0}, {0, std::cos(c), -std::sin(c)}, {0, std::sin(c), std::cos(c)}};
  double zy[3][3] = {};
  double r[3][3] = {};
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      for (int k = 0; k < 3; ++k) zy[i][j] += rz[i][k] * ry[k][j];
    }
  }
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      for (int k = 0; k < 3; ++k) r[i][j] += zy[i][k] * rx[k][j];
    }
  }
  const double t[3] = {1.25 + static_cast<double>(n), -2.5, 3.75};
  std::array<double, 16> m{};
  for (int row = 0; row < 3; ++row) {
    for (int col = 0; col < 3; ++col) m[4 * row + col] = r[row][col];
    m[4 * row + 3] = t[row];
  }
  m[15] = 1.0;
  return m;
}

inline ReferenceScanFields cartesian_scan(std::uint8_t code, std::uint64_t n,
                                          std::uint32_t width = 16, std::uint32_t height = 12) {
  ReferenceScanFields f;
  f.sequence = 0x0102030405060708ull + n;  // eight different bytes
  f.timestamp_s = 1712345678.123456789 + 0.0371 * static_cast<double>(n);
  f.pose_row_major = rigid_pose_row_major(n);
  f.pixel_format_code = code;
  f.width = width;
  f.height = height;
  f.geometry = ReferenceCartesian{{3.125e-4, 4.7e-4}, {-0.0123, 0.00456}};
  f.pixels = wire_pixels(code, width, height, n);
  return f;
}

// Beams between −35.5° and 42.25°, ranges 0.75 … 31.5 m; with a list, one increasing angle
// per column, spaced unevenly.
inline ReferenceScanFields fan_scan(std::uint8_t code, std::uint64_t n, bool per_beam,
                                    std::uint32_t width = 9, std::uint32_t height = 14) {
  ReferenceScanFields f = cartesian_scan(code, n, width, height);
  ReferenceFan fan;
  fan.angle_start_deg = -35.5;
  fan.angle_stop_deg = 42.25;
  fan.range_start_m = 0.75;
  fan.range_stop_m = 31.5;
  if (per_beam) {
    for (std::uint32_t c = 0; c < width; ++c) {
      const double x = static_cast<double>(c) / static_cast<double>(width);
      fan.beam_angles_deg.push_back(-33.0 + 60.0 * x + 10.0 * x * x);
    }
  }
  f.geometry = fan;
  return f;
}

// Checks every field of a decoded scan against what the reference encoder wrote.
// `metadata`: what the document says the fields' metadata block means (none: unknown).
inline void expect_scan(const Scan& scan, const ReferenceScanFields& f,
                        const ScanMetadata& metadata = {}) {
  EXPECT_EQ(scan.sequence, f.sequence);
  EXPECT_EQ(bits(scan.timestamp_s), bits(f.timestamp_s)) << scan.timestamp_s;
  for (int k = 0; k < 16; ++k) {
    // Wire element k is row k / 4, column k % 4; glm indexes [column][row].
    EXPECT_EQ(bits(scan.pose[k % 4][k / 4]), bits(f.pose_row_major[k]))
        << "pose element " << k << " (row " << k / 4 << ", column " << k % 4
        << "): " << scan.pose[k % 4][k / 4] << " ≠ " << f.pose_row_major[k];
  }
  EXPECT_EQ(scan.pixel_format, documented_format(f.pixel_format_code))
      << "code " << int{f.pixel_format_code} << " decoded as " << to_string(scan.pixel_format);
  EXPECT_EQ(scan.width, f.width);
  EXPECT_EQ(scan.height, f.height);
  const auto& e = f.valid_extent;
  if (e == std::array<std::uint32_t, 4>{0, 0, 0, 0}) {
    EXPECT_FALSE(scan.valid_extent.has_value()) << "all-zero extent: the whole image";
  } else {
    EXPECT_EQ(scan.valid_extent, (PixelRect{e[0], e[1], e[2], e[3]}));
  }
  if (const auto* cartesian = std::get_if<ReferenceCartesian>(&f.geometry)) {
    const auto* decoded = std::get_if<CartesianGeometry>(&scan.geometry);
    ASSERT_NE(decoded, nullptr) << "decoded as " << geometry_type_name(scan.geometry);
    for (int i = 0; i < 2; ++i) {
      EXPECT_EQ(bits(decoded->spacing_m[i]), bits(cartesian->spacing_m[i])) << "spacing " << i;
      EXPECT_EQ(bits(decoded->origin_m[i]), bits(cartesian->origin_m[i])) << "origin " << i;
    }
  } else {
    const auto& fan = std::get<ReferenceFan>(f.geometry);
    const auto* decoded = std::get_if<FanGeometry>(&scan.geometry);
    ASSERT_NE(decoded, nullptr) << "decoded as " << geometry_type_name(scan.geometry);
    EXPECT_EQ(bits(decoded->angle_start_deg), bits(fan.angle_start_deg));
    EXPECT_EQ(bits(decoded->angle_stop_deg), bits(fan.angle_stop_deg));
    EXPECT_EQ(bits(decoded->range_start_m), bits(fan.range_start_m));
    EXPECT_EQ(bits(decoded->range_stop_m), bits(fan.range_stop_m));
    ASSERT_EQ(decoded->beam_angles_deg.size(), fan.beam_angles_deg.size());
    for (std::size_t i = 0; i < fan.beam_angles_deg.size(); ++i) {
      EXPECT_EQ(bits(decoded->beam_angles_deg[i]), bits(fan.beam_angles_deg[i])) << "beam " << i;
    }
  }
  EXPECT_EQ(scan.pixels, native_pixels(f.pixels, documented_bytes_per_pixel(f.pixel_format_code)));
  EXPECT_EQ(scan.metadata.modality, metadata.modality)
      << to_string(scan.metadata.modality) << " ≠ " << to_string(metadata.modality);
  EXPECT_EQ(scan.metadata.db.has_value(), metadata.db.has_value());
  if (scan.metadata.db && metadata.db) {
    EXPECT_EQ(scan.metadata.db->quantity, metadata.db->quantity)
        << to_string(scan.metadata.db->quantity) << " ≠ " << to_string(metadata.db->quantity);
    EXPECT_EQ(bits(scan.metadata.db->at_zero_db), bits(metadata.db->at_zero_db));
    EXPECT_EQ(bits(scan.metadata.db->at_one_db), bits(metadata.db->at_one_db));
  }
  // The bottom, read from the block's tag-3 entry as the document lays it out: little-endian
  // f32 per column, bit for bit (NaN: no detection).
  std::vector<std::uint32_t> bottom;
  if (f.metadata) {
    for (const testing::ReferenceMetadataEntry& entry : f.metadata->entries) {
      if (entry.tag != 3) continue;
      for (std::size_t at = 0; at + 4 <= entry.value.size(); at += 4) {
        bottom.push_back(std::uint32_t{entry.value[at]} | std::uint32_t{entry.value[at + 1]} << 8 |
                         std::uint32_t{entry.value[at + 2]} << 16 |
                         std::uint32_t{entry.value[at + 3]} << 24);
      }
    }
  }
  ASSERT_EQ(scan.bottom_range_m.size(), bottom.size());
  for (std::size_t c = 0; c < bottom.size(); ++c) {
    EXPECT_EQ(std::bit_cast<std::uint32_t>(scan.bottom_range_m[c]), bottom[c]) << "column " << c;
  }
}

inline std::string describe(const DecodeEvent& event) {
  if (const auto* decoded = std::get_if<DecodedScan>(&event)) {
    return fmt::format("scan sequence {:#x} at stream byte {}", decoded->scan.sequence,
                       decoded->stream_offset);
  }
  const auto& r = std::get<Rejected>(event);
  return fmt::format("{} at stream byte {}: {}", to_string(r.reason), r.stream_offset, r.message);
}

// What a stream must decode to: a scan, or a rejection of the frame starting at a byte.
struct ExpectRejection {
  FrameRejection reason;
  std::uint64_t stream_offset;
};
// A scan, and the metadata the document says its block means.
struct ExpectScan {
  ReferenceScanFields fields;
  ScanMetadata metadata;
};
using Expected = std::variant<ExpectScan, ExpectRejection>;

// A stream of reference frames and the events it must decode to.
struct Stream {
  std::vector<std::uint8_t> bytes;
  std::vector<Expected> expected;

  Stream& scan(const ReferenceScanFields& fields, const ScanMetadata& metadata = {}) {
    append(reference_scan_frame(fields));
    expected.emplace_back(ExpectScan{fields, metadata});
    return *this;
  }
  Stream& rejected(const ReferenceScanFields& fields, FrameRejection reason) {
    expected.emplace_back(ExpectRejection{reason, bytes.size()});
    append(reference_scan_frame(fields));
    return *this;
  }
  void append(const std::vector<std::uint8_t>& frame) {
    bytes.insert(bytes.end(), frame.begin(), frame.end());
  }
};

inline constexpr std::size_t kWhole = std::numeric_limits<std::size_t>::max();
inline constexpr std::array<std::size_t, 3> kPieceSizes = {kWhole, 1, 7};

// Feeds `bytes` to a fresh decoder in pieces of `piece` bytes, taking every event as it
// becomes available, then finishes the stream.
inline std::vector<DecodeEvent> decode(std::span<const std::uint8_t> bytes, std::size_t piece) {
  FrameDecoder decoder;
  std::vector<DecodeEvent> events;
  for (std::size_t at = 0; at < bytes.size(); at += std::min(piece, bytes.size() - at)) {
    decoder.feed(bytes.subspan(at, std::min(piece, bytes.size() - at)));
    while (auto event = decoder.next()) events.push_back(std::move(*event));
  }
  for (Rejected& r : decoder.finish()) events.emplace_back(std::move(r));
  return events;
}

inline void expect_events(const std::vector<DecodeEvent>& events,
                          const std::vector<Expected>& expected) {
  std::string got;
  for (const DecodeEvent& e : events) got += "\n  " + describe(e);
  ASSERT_EQ(events.size(), expected.size()) << "decoded:" << got;
  for (std::size_t i = 0; i < expected.size(); ++i) {
    SCOPED_TRACE(fmt::format("event {}: {}", i, describe(events[i])));
    if (const auto* scan = std::get_if<ExpectScan>(&expected[i])) {
      const auto* decoded = std::get_if<DecodedScan>(&events[i]);
      ASSERT_NE(decoded, nullptr) << "expected scan sequence " << scan->fields.sequence;
      expect_scan(decoded->scan, scan->fields, scan->metadata);
    } else {
      const auto& want = std::get<ExpectRejection>(expected[i]);
      const auto* rejected = std::get_if<Rejected>(&events[i]);
      ASSERT_NE(rejected, nullptr) << "expected " << to_string(want.reason);
      EXPECT_EQ(rejected->reason, want.reason)
          << to_string(rejected->reason) << " ≠ " << to_string(want.reason);
      EXPECT_EQ(rejected->stream_offset, want.stream_offset);
    }
  }
}

inline void expect_stream_decodes(const Stream& stream) {
  for (std::size_t piece : kPieceSizes) {
    SCOPED_TRACE(piece == kWhole ? std::string("fed whole") : fmt::format("{}-byte pieces", piece));
    expect_events(decode(stream.bytes, piece), stream.expected);
  }
}

// A bad frame between two valid ones: rejected for `reason`, both neighbours decoded.
inline void expect_rejected_between_valid(const ReferenceScanFields& bad, FrameRejection reason) {
  Stream stream;
  stream.scan(cartesian_scan(kCodeU16, 1)).rejected(bad, reason).scan(cartesian_scan(kCodeU8, 3));
  expect_stream_decodes(stream);
}

}  // namespace echoslice::io::conformance
