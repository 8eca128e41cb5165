// The scan wire protocol: round trips bit-exact, and the malformed-frame battery — each bad
// frame rejected with its reason, every valid scan before and after it decoded.

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <zlib.h>

#include "echoslice/io/wire/wire_protocol.hpp"
#include "reference/scan_factory.hpp"

namespace echoslice::io {
namespace {

using ::testing::HasSubstr;

Scan scan_number(std::uint64_t n, PixelFormat format = PixelFormat::U8) {
  Scan scan = testing::make_scan(7, 5, format);
  scan.sequence = n;
  scan.timestamp_s = 100.0 + 0.5 * static_cast<double>(n);
  scan.pose[3] = glm::dvec4(1.5 * static_cast<double>(n), -2.0, 3.25, 1.0);
  return scan;
}

void expect_same(const Scan& a, const Scan& b) {
  EXPECT_EQ(a.sequence, b.sequence);
  EXPECT_EQ(std::memcmp(&a.timestamp_s, &b.timestamp_s, sizeof(double)), 0);
  for (int i = 0; i < 16; ++i) EXPECT_EQ(pose_element(a.pose, i), pose_element(b.pose, i));
  EXPECT_EQ(a.geometry, b.geometry);
  EXPECT_EQ(a.pixel_format, b.pixel_format);
  EXPECT_EQ(a.width, b.width);
  EXPECT_EQ(a.height, b.height);
  EXPECT_EQ(a.valid_extent, b.valid_extent);
  EXPECT_EQ(a.pixels, b.pixels);
  EXPECT_EQ(a.metadata, b.metadata);
}

struct Decoded {
  std::vector<Scan> scans;
  std::vector<Rejected> rejected;
};

// Feeds `stream` in pieces of `piece` bytes (0: all at once), then ends it.
Decoded decode(const std::vector<std::uint8_t>& stream, std::size_t piece = 0,
               DecoderLimits limits = {}) {
  FrameDecoder decoder(limits);
  Decoded out;
  auto drain = [&] {
    while (auto event = decoder.next()) {
      if (auto* scan = std::get_if<DecodedScan>(&*event)) {
        out.scans.push_back(std::move(scan->scan));
      } else {
        out.rejected.push_back(std::get<Rejected>(*event));
      }
    }
  };
  const std::size_t step = piece == 0 ? std::max<std::size_t>(stream.size(), 1) : piece;
  for (std::size_t at = 0; at < stream.size(); at += step) {
    const std::size_t n = std::min(step, stream.size() - at);
    decoder.feed(std::span(stream.data() + at, n));
    drain();
  }
  for (const Rejected& r : decoder.finish()) out.rejected.push_back(r);
  return out;
}

void append(std::vector<std::uint8_t>& stream, const std::vector<std::uint8_t>& bytes) {
  stream.insert(stream.end(), bytes.begin(), bytes.end());
}

TEST(WireProtocol, RoundTripsEveryFormatAndGeometryBitExact) {
  std::vector<Scan> scans;
  scans.push_back(scan_number(1, PixelFormat::U8));
  scans.push_back(scan_number(2, PixelFormat::U16));
  scans.push_back(scan_number(3, PixelFormat::F32));
  Scan fan = scan_number(4);
  FanGeometry f;
  f.angle_start_deg = -60.0;
  f.angle_stop_deg = 60.0;
  f.range_start_m = 0.5;
  f.range_stop_m = 80.0;
  f.beam_angles_deg = {-50.0, -30.0, -10.0, 0.0, 10.0, 30.0, 50.0};
  fan.geometry = f;
  fan.valid_extent = PixelRect{1, 1, 5, 3};
  scans.push_back(fan);
  Scan fine = scan_number(5);
  fine.timestamp_s = 1.0 / 3.0;  // every bit of a double survives
  scans.push_back(fine);
  Scan sonar = scan_number(6);
  sonar.metadata = {Modality::Sonar, DbScale{DbQuantity::Sv, -1.0 / 3.0, 20.0}};
  scans.push_back(sonar);
  Scan ultrasound = scan_number(7, PixelFormat::U16);
  ultrasound.metadata.modality = Modality::Ultrasound;
  scans.push_back(ultrasound);
  std::vector<std::uint8_t> stream;
  for (const Scan& s : scans) append(stream, encode_scan(s));
  for (std::size_t piece : {std::size_t{0}, std::size_t{1}, std::size_t{7}, std::size_t{100}}) {
    const Decoded d = decode(stream, piece);
    ASSERT_EQ(d.scans.size(), scans.size()) << "piece " << piece;
    EXPECT_TRUE(d.rejected.empty()) << d.rejected.front().message;
    for (std::size_t i = 0; i < scans.size(); ++i) expect_same(d.scans[i], scans[i]);
  }
}

TEST(WireProtocol, FrameLayoutIsTheDocumentedOne) {
  const Scan scan = scan_number(9);
  const std::vector<std::uint8_t> frame = encode_scan(scan);
  ASSERT_GE(frame.size(), kFrameHeaderBytes);
  EXPECT_EQ(std::string(frame.begin(), frame.begin() + 4), "ESLC");
  EXPECT_EQ(frame[4] | frame[5] << 8, 2);  // version, little-endian
  EXPECT_EQ(frame[6] | frame[7] << 8, 1);  // kind: scan
  const std::uint32_t length = frame[8] | frame[9] << 8 | frame[10] << 16 | frame[11] << 24;
  EXPECT_EQ(length, frame.size() - kFrameHeaderBytes);
  const std::uint32_t crc =
      frame[12] | frame[13] << 8 | frame[14] << 16 | static_cast<std::uint32_t>(frame[15]) << 24;
  EXPECT_EQ(crc, crc32(crc32(0L, Z_NULL, 0), frame.data() + kFrameHeaderBytes, length));
  // Body: sequence u64, timestamp f64, pose 16 × f64 row-major, …
  std::uint64_t sequence;
  std::memcpy(&sequence, frame.data() + 16, 8);
  EXPECT_EQ(sequence, 9u);
  double translation_x;
  std::memcpy(&translation_x, frame.data() + 16 + 16 + 3 * 8, 8);  // row 0, column 3
  EXPECT_EQ(translation_x, 13.5);
  // … the payload: width·height bytes of u8, then the metadata block: version 2, one entry,
  // tag 1 (modality) of length 1, 0 = unknown.
  const std::vector<std::uint8_t> block = {2, 0, 1, 0, 1, 0, 1, 0, 0, 0, 0};
  EXPECT_TRUE(std::equal(block.begin(), block.end(), frame.end() - 11));
  EXPECT_TRUE(std::equal(scan.pixels.begin(), scan.pixels.end(), frame.end() - 11 - 35));
}

TEST(WireProtocol, TheMetadataBlockHoldsModalityThenTheDbScale) {
  Scan scan = scan_number(3);
  scan.metadata = {Modality::Ultrasound, DbScale{DbQuantity::Ts, -60.0, 0.5}};
  const std::vector<std::uint8_t> frame = encode_scan(scan);
  const std::size_t block = frame.size() - (4 + 7 + 30);
  EXPECT_EQ(std::vector<std::uint8_t>(frame.begin() + static_cast<std::ptrdiff_t>(block),
                                      frame.begin() + static_cast<std::ptrdiff_t>(block) + 19),
            (std::vector<std::uint8_t>{2, 0, 2, 0, 1, 0, 1, 0, 0, 0, 2,  // ultrasound
                                       2, 0, 24, 0, 0, 0, 2, 0}));       // tag 2, TS
  double at_one;
  std::memcpy(&at_one, frame.data() + frame.size() - 8, 8);
  EXPECT_EQ(at_one, 0.5);
}

// A stream with one bad frame between valid scans 1 and 2: the bad one is rejected with
// `reason`, both valid ones arrive, whatever the piece size.
void expect_rejected_between_valid(const std::vector<std::uint8_t>& bad, FrameRejection reason,
                                   const std::string& message_part, DecoderLimits limits = {},
                                   std::size_t rejections = 1) {
  std::vector<std::uint8_t> stream;
  append(stream, encode_scan(scan_number(1)));
  append(stream, bad);
  append(stream, encode_scan(scan_number(2)));
  for (std::size_t piece : {std::size_t{0}, std::size_t{1}, std::size_t{13}}) {
    const Decoded d = decode(stream, piece, limits);
    ASSERT_EQ(d.scans.size(), 2u) << to_string(reason) << ", piece " << piece;
    EXPECT_EQ(d.scans[0].sequence, 1u);
    EXPECT_EQ(d.scans[1].sequence, 2u);
    ASSERT_FALSE(d.rejected.empty()) << to_string(reason);
    EXPECT_EQ(d.rejected.front().reason, reason) << d.rejected.front().message;
    EXPECT_THAT(d.rejected.front().message, HasSubstr(message_part));
    // As many rejections however the bytes arrive (a garbage run is reported once).
    EXPECT_EQ(d.rejected.size(), rejections) << to_string(reason) << ", piece " << piece;
    for (const Rejected& r : d.rejected) EXPECT_NE(r.reason, FrameRejection::Truncated);
  }
}

std::vector<std::uint8_t> with_crc_fixed(std::vector<std::uint8_t> frame) {
  const std::uint32_t crc =
      static_cast<std::uint32_t>(crc32(crc32(0L, Z_NULL, 0), frame.data() + kFrameHeaderBytes,
                                       static_cast<uInt>(frame.size() - kFrameHeaderBytes)));
  std::memcpy(frame.data() + 12, &crc, 4);
  return frame;
}

TEST(WireProtocol, MalformedFramesAreRejectedWithTheirReasonAndTheScansAroundThemKept) {
  const std::vector<std::uint8_t> good = encode_scan(scan_number(5));

  expect_rejected_between_valid({'h', 'e', 'l', 'l', 'o', ' ', 0, 1, 2, 'E', 'S'},
                                FrameRejection::Garbage, "not a frame");

  auto bad_magic = good;
  bad_magic[1] = 'X';
  expect_rejected_between_valid(bad_magic, FrameRejection::Garbage, "no \"ESLC\" magic");

  auto version = good;
  version[4] = 7;
  expect_rejected_between_valid(version, FrameRejection::BadVersion, "protocol version 7");
  version[4] = 0;
  expect_rejected_between_valid(version, FrameRejection::BadVersion, "protocol version 0");

  // Version 2 with the block's last byte cut off (length and checksum agreeing).
  auto short_block = good;
  short_block.pop_back();
  const std::uint32_t short_length = static_cast<std::uint32_t>(short_block.size() - 16);
  std::memcpy(short_block.data() + 8, &short_length, 4);
  expect_rejected_between_valid(with_crc_fixed(short_block), FrameRejection::Malformed,
                                "metadata entry 0 of 1");

  auto kind = good;
  kind[6] = 9;
  expect_rejected_between_valid(kind, FrameRejection::UnknownKind, "frame kind 9");

  auto checksum = good;
  checksum[kFrameHeaderBytes + 40] ^= 0x10;  // a pose bit flips on the way
  expect_rejected_between_valid(checksum, FrameRejection::BadChecksum, "CRC-32");

  auto oversized = good;
  const std::uint32_t huge = 0x7fffffff;
  std::memcpy(oversized.data() + 8, &huge, 4);
  DecoderLimits limits;
  limits.max_body_bytes = 1u << 20;
  // The untrusted length is skipped past its magic; the rest of that frame is garbage.
  expect_rejected_between_valid(oversized, FrameRejection::Oversized, "exceeds the limit", limits,
                                2);

  Scan nan_pose = scan_number(6);
  nan_pose.pose[3][0] = std::numeric_limits<double>::quiet_NaN();
  expect_rejected_between_valid(encode_scan(nan_pose), FrameRejection::InvalidScan, "pose");

  Scan zero = scan_number(7);
  zero.width = 0;
  zero.pixels.clear();
  expect_rejected_between_valid(encode_scan(zero), FrameRejection::InvalidScan, "scan 7");

  Scan mismatch = scan_number(8);
  mismatch.pixels.resize(mismatch.pixels.size() - 3);  // dimensions say 35 bytes
  expect_rejected_between_valid(encode_scan(mismatch), FrameRejection::Malformed,
                                "7×5 u8 pixels need 35");

  // A body cut short inside the pose, with a length and checksum that agree with it.
  auto cut = std::vector<std::uint8_t>(good.begin(), good.begin() + kFrameHeaderBytes + 60);
  const std::uint32_t cut_length = 60;
  std::memcpy(cut.data() + 8, &cut_length, 4);
  expect_rejected_between_valid(with_crc_fixed(cut), FrameRejection::Malformed,
                                "cut short in the pose");
}

TEST(WireProtocol, AStreamEndingInsideAFrameReportsTheTruncationAndKeepsWhatCameBefore) {
  std::vector<std::uint8_t> stream;
  append(stream, encode_scan(scan_number(1)));
  append(stream, encode_scan(scan_number(2)));
  const auto third = encode_scan(scan_number(3));
  stream.insert(stream.end(), third.begin(), third.begin() + 30);  // the sender died here
  const Decoded d = decode(stream, 5);
  ASSERT_EQ(d.scans.size(), 2u);
  ASSERT_EQ(d.rejected.size(), 1u);
  EXPECT_EQ(d.rejected[0].reason, FrameRejection::Truncated);
  EXPECT_EQ(d.rejected[0].bytes, 30u);
  EXPECT_THAT(d.rejected[0].message, HasSubstr("ended 30 bytes into a frame"));
}

TEST(WireProtocol, RejectionsNameTheStreamOffset) {
  std::vector<std::uint8_t> stream = encode_scan(scan_number(1));
  const std::size_t first = stream.size();
  auto bad = encode_scan(scan_number(2));
  bad[4] = 3;
  append(stream, bad);
  const Decoded d = decode(stream);
  ASSERT_EQ(d.rejected.size(), 1u);
  EXPECT_EQ(d.rejected[0].stream_offset, first);
  EXPECT_EQ(d.rejected[0].bytes, bad.size());
  EXPECT_THAT(d.rejected[0].message, HasSubstr(fmt::format("stream byte {}", first)));
}

}  // namespace
}  // namespace echoslice::io
