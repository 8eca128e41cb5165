// Conformance of the decoder to docs/protocol.md's metadata block (version 2), checked with
// the reference encoder written from the document's tables: version-1 frames still decode,
// with unknown metadata; each documented modality and dB quantity decodes; unknown tags are
// stepped over by their length; a block that breaks the rules is malformed and the frames
// around it kept; TCP, UDP fragments and USB packets carry version-2 frames unchanged.

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <boost/asio.hpp>

#include "clients/source_waits.hpp"
#include "echoslice/io/sources/tcp_scan_server.hpp"
#include "echoslice/io/sources/udp_scan_receiver.hpp"
#include "echoslice/io/sources/usb_scan_source.hpp"
#include "wire_conformance_support.hpp"

namespace echoslice::io {
namespace {

using namespace conformance;
using testing::reference_bottom_entry;
using testing::reference_db_scale_entry;
using testing::reference_fragments;
using testing::reference_modality_entry;
using testing::ReferenceMetadataBlock;
using testing::ReferenceMetadataEntry;

// docs/protocol.md, the metadata block's codes.
constexpr std::uint8_t kModalityUnknown = 0;
constexpr std::uint8_t kModalitySonar = 1;
constexpr std::uint8_t kModalityUltrasound = 2;
constexpr std::uint8_t kModalityOther = 3;
constexpr std::uint8_t kQuantityAmplitude = 0;
constexpr std::uint8_t kQuantitySv = 1;
constexpr std::uint8_t kQuantityTs = 2;

ReferenceScanFields with_block(ReferenceScanFields f, std::vector<ReferenceMetadataEntry> entries,
                               std::uint16_t version = 1) {
  f.metadata = ReferenceMetadataBlock{version, std::nullopt, std::move(entries), {}};
  return f;
}

// Sonar, Sv from −90 dB (intensity 0) to −30 dB (intensity 1): what such a block means.
ReferenceScanFields sonar_sv_scan(std::uint64_t n) {
  return with_block(cartesian_scan(kCodeU8, n), {reference_modality_entry(kModalitySonar),
                                                 reference_db_scale_entry(kQuantitySv, -90, -30)});
}
const ScanMetadata kSonarSv{Modality::Sonar, DbScale{DbQuantity::Sv, -90.0, -30.0}};

TEST(WireMetadataConformance, TheReferenceEncoderWritesTheDocumentedBlock) {
  ReferenceScanFields f = cartesian_scan(kCodeU8, 0, 2, 1);
  f.pixels = {0xAA, 0xBB};
  f = with_block(f, {reference_modality_entry(kModalityUltrasound),
                     reference_db_scale_entry(kQuantityTs, -0.5, 2.0)});
  const std::vector<std::uint8_t> frame = reference_scan_frame(f);
  const std::size_t v1_body = 8 + 8 + 128 + 4 + 8 + 16 + 32 + 8 + 2;
  ASSERT_EQ(frame.size(), 16 + v1_body + 4 + (6 + 1) + (6 + 24));
  EXPECT_EQ(frame[4], 2);  // protocol version 2
  EXPECT_EQ(frame[5], 0);
  const std::uint8_t* block = frame.data() + 16 + v1_body;
  EXPECT_EQ(block[-2], 0xAA);  // the pixels end where the block starts
  EXPECT_EQ(block[-1], 0xBB);
  EXPECT_EQ(std::vector<std::uint8_t>(block, block + 11),
            (std::vector<std::uint8_t>{1, 0, 2, 0,              // version 1, 2 entries
                                       1, 0, 1, 0, 0, 0, 2}));  // tag 1, length 1, ultrasound
  EXPECT_EQ(std::vector<std::uint8_t>(block + 11, block + 25),
            (std::vector<std::uint8_t>{2, 0, 24, 0, 0, 0,          // tag 2, length 24
                                       2, 0, 0, 0, 0, 0, 0, 0}));  // TS, 7 reserved
  EXPECT_EQ(std::vector<std::uint8_t>(block + 25, block + 33),     // −0.5 as f64
            (std::vector<std::uint8_t>{0, 0, 0, 0, 0, 0, 0xE0, 0xBF}));
  EXPECT_EQ(std::vector<std::uint8_t>(block + 33, block + 41),  // 2.0 as f64
            (std::vector<std::uint8_t>{0, 0, 0, 0, 0, 0, 0, 0x40}));
}

TEST(WireMetadataConformance, VersionOneFramesStillDecodeWithUnknownMetadata) {
  // Today's senders (version 1, no block) beside version-2 frames, in one stream.
  Stream stream;
  stream.scan(cartesian_scan(kCodeU16, 1))
      .scan(sonar_sv_scan(2), kSonarSv)
      .scan(fan_scan(kCodeF32, 3, true))
      .scan(sonar_sv_scan(4), kSonarSv);
  expect_stream_decodes(stream);
}

TEST(WireMetadataConformance, EveryDocumentedModalityAndQuantityDecodes) {
  const std::pair<std::uint8_t, Modality> modalities[] = {
      {kModalityUnknown, Modality::Unknown},
      {kModalitySonar, Modality::Sonar},
      {kModalityUltrasound, Modality::Ultrasound},
      {kModalityOther, Modality::Other}};
  const std::pair<std::uint8_t, DbQuantity> quantities[] = {
      {kQuantityAmplitude, DbQuantity::Amplitude},
      {kQuantitySv, DbQuantity::Sv},
      {kQuantityTs, DbQuantity::Ts}};
  Stream stream;
  std::uint64_t n = 1;
  for (const auto& [code, modality] : modalities) {
    stream.scan(with_block(cartesian_scan(kCodeU8, n++), {reference_modality_entry(code)}),
                ScanMetadata{modality, std::nullopt});
  }
  for (const auto& [code, quantity] : quantities) {
    // The dB scale alone: the modality stays unknown. Ends in either order, fractions exact.
    stream.scan(with_block(fan_scan(kCodeU16, n++, false),
                           {reference_db_scale_entry(code, 12.375, -64.0625)}),
                ScanMetadata{Modality::Unknown, DbScale{quantity, 12.375, -64.0625}});
  }
  // The entries in the other order, and an empty block.
  stream.scan(
      with_block(cartesian_scan(kCodeF32, n++), {reference_db_scale_entry(kQuantitySv, -90, -30),
                                                 reference_modality_entry(kModalitySonar)}),
      kSonarSv);
  stream.scan(with_block(cartesian_scan(kCodeU8, n++), {}), ScanMetadata{});
  expect_stream_decodes(stream);
}

TEST(WireMetadataConformance, UnknownTagsAreSteppedOverByTheirLength) {
  // Values that would mislead a decoder reading them: a magic, a modality code, a length.
  const std::vector<std::uint8_t> decoy = {'E', 'S', 'L', 'C', 2, 0, 1, 0, 0xff, 0xff, 0xff, 0x7f};
  Stream stream;
  stream.scan(
      with_block(cartesian_scan(kCodeU8, 1),
                 {ReferenceMetadataEntry{5, decoy, std::nullopt},
                  reference_modality_entry(kModalityUltrasound),
                  ReferenceMetadataEntry{0xffff, {}, std::nullopt},
                  reference_db_scale_entry(kQuantityTs, -70, -10),
                  ReferenceMetadataEntry{77, std::vector<std::uint8_t>(1000, 1), std::nullopt}}),
      ScanMetadata{Modality::Ultrasound, DbScale{DbQuantity::Ts, -70.0, -10.0}});
  // A later block version, with a tag of its own: read the same way.
  stream.scan(with_block(cartesian_scan(kCodeU16, 2),
                         {reference_modality_entry(kModalityOther),
                          ReferenceMetadataEntry{4, {1, 2, 3}, std::nullopt}},
                         7),
              ScanMetadata{Modality::Other, std::nullopt});
  expect_stream_decodes(stream);
}

TEST(WireMetadataConformance, AnEntryThatOverrunsTheBodyIsMalformed) {
  {
    SCOPED_TRACE("an unknown tag's length one past the body's end");
    ReferenceScanFields bad = with_block(
        cartesian_scan(kCodeU8, 2),
        {reference_modality_entry(kModalitySonar), ReferenceMetadataEntry{9, {1, 2, 3}, 4}});
    expect_rejected_between_valid(bad, FrameRejection::Malformed);
  }
  {
    SCOPED_TRACE("a length of 2^32 - 1");
    ReferenceScanFields bad = with_block(
        cartesian_scan(kCodeU8, 2),
        {ReferenceMetadataEntry{9, {1, 2, 3}, std::numeric_limits<std::uint32_t>::max()}});
    expect_rejected_between_valid(bad, FrameRejection::Malformed);
  }
  {
    SCOPED_TRACE("a known tag's length past the end");
    ReferenceScanFields bad =
        with_block(cartesian_scan(kCodeU8, 2), {ReferenceMetadataEntry{1, {1}, 2}});
    expect_rejected_between_valid(bad, FrameRejection::Malformed);
  }
  {
    SCOPED_TRACE("an entry count above the entries given");
    ReferenceScanFields bad =
        with_block(cartesian_scan(kCodeU8, 2), {reference_modality_entry(kModalitySonar)});
    bad.metadata->count = 2;
    expect_rejected_between_valid(bad, FrameRejection::Malformed);
  }
  {
    SCOPED_TRACE("an entry header cut short");
    ReferenceScanFields bad = with_block(cartesian_scan(kCodeU8, 2), {});
    bad.metadata->count = 1;
    bad.metadata->trailing = {1, 0, 1};
    expect_rejected_between_valid(bad, FrameRejection::Malformed);
  }
  {
    SCOPED_TRACE("bytes after the last entry");
    ReferenceScanFields bad =
        with_block(cartesian_scan(kCodeU8, 2), {reference_modality_entry(kModalitySonar)});
    bad.metadata->trailing = {0};
    expect_rejected_between_valid(bad, FrameRejection::Malformed);
  }
  {
    SCOPED_TRACE("a version-2 frame without its block");
    ReferenceScanFields no_block = cartesian_scan(kCodeU8, 2);
    Stream stream;
    stream.scan(cartesian_scan(kCodeU16, 1));
    stream.expected.emplace_back(ExpectRejection{FrameRejection::Malformed, stream.bytes.size()});
    stream.append(testing::reference_frame(testing::reference_scan_body(no_block), 1, 2));
    stream.scan(sonar_sv_scan(3), kSonarSv);
    expect_stream_decodes(stream);
  }
}

TEST(WireMetadataConformance, KnownTagsOutsideTheTableAreMalformed) {
  const auto bad_with = [](std::vector<ReferenceMetadataEntry> entries, std::uint16_t version = 1) {
    return with_block(cartesian_scan(kCodeU8, 2), std::move(entries), version);
  };
  const std::pair<const char*, ReferenceScanFields> cases[] = {
      {"block version 0", bad_with({reference_modality_entry(kModalitySonar)}, 0)},
      {"modality code 4", bad_with({reference_modality_entry(4)})},
      {"modality code 255", bad_with({reference_modality_entry(255)})},
      {"quantity code 3", bad_with({reference_db_scale_entry(3, -90, -30)})},
      {"a reserved byte set", bad_with({reference_db_scale_entry(kQuantitySv, -90, -30, 1)})},
      {"modality of length 2", bad_with({ReferenceMetadataEntry{1, {1, 0}, std::nullopt}})},
      {"modality of length 0", bad_with({ReferenceMetadataEntry{1, {}, std::nullopt}})},
      {"dB scale of length 16",
       bad_with({ReferenceMetadataEntry{2, std::vector<std::uint8_t>(16, 0), std::nullopt}})},
      {"modality twice",
       bad_with({reference_modality_entry(kModalitySonar), reference_modality_entry(1)})},
      {"dB scale twice", bad_with({reference_db_scale_entry(kQuantitySv, -90, -30),
                                   reference_db_scale_entry(kQuantitySv, -90, -30)})},
  };
  for (const auto& [what, bad] : cases) {
    SCOPED_TRACE(what);
    expect_rejected_between_valid(bad, FrameRejection::Malformed);
  }
}

TEST(WireMetadataConformance, ADbScaleWithoutTwoFiniteDifferentEndsIsAnInvalidScan) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  for (const auto& [zero, one] :
       {std::pair{nan, -30.0}, std::pair{-90.0, inf}, std::pair{-40.0, -40.0}}) {
    SCOPED_TRACE(fmt::format("dB range [{}, {}]", zero, one));
    expect_rejected_between_valid(
        with_block(cartesian_scan(kCodeU8, 2), {reference_db_scale_entry(kQuantitySv, zero, one)}),
        FrameRejection::InvalidScan);
  }
}

TEST(WireMetadataConformance, TheBottomDecodesOneRangePerColumnWithNanForNone) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  Stream stream;
  stream.scan(with_block(fan_scan(kCodeU8, 1, false, 4, 3),
                         {reference_modality_entry(kModalitySonar),
                          reference_bottom_entry({12.5f, nan, 0.0f, 99.25f})}),
              ScanMetadata{Modality::Sonar, std::nullopt});
  // Alone, before the modality, on a cartesian image.
  stream.scan(with_block(cartesian_scan(kCodeU16, 2, 2, 1),
                         {reference_bottom_entry({0.03125f, 1e-6f}),
                          reference_modality_entry(kModalityUltrasound)}),
              ScanMetadata{Modality::Ultrasound, std::nullopt});
  expect_stream_decodes(stream);
}

TEST(WireMetadataConformance, ABottomThatBreaksTheRulesIsRejected) {
  const float inf = std::numeric_limits<float>::infinity();
  const auto fan_with = [](std::vector<ReferenceMetadataEntry> entries) {
    return with_block(fan_scan(kCodeU8, 2, false, 4, 3), std::move(entries));
  };
  const std::pair<const char*, ReferenceScanFields> malformed[] = {
      {"a length of 6 (not 4 a column)",
       fan_with({ReferenceMetadataEntry{3, std::vector<std::uint8_t>(6, 0), std::nullopt}})},
      {"a length of 0", fan_with({ReferenceMetadataEntry{3, {}, std::nullopt}})},
      {"given twice",
       fan_with({reference_bottom_entry({1, 2, 3, 4}), reference_bottom_entry({1, 2, 3, 4})})},
  };
  for (const auto& [what, bad] : malformed) {
    SCOPED_TRACE(what);
    expect_rejected_between_valid(bad, FrameRejection::Malformed);
  }
  // Well formed, but not one range per column of the 4, or a range no beam can have.
  const std::pair<const char*, ReferenceScanFields> invalid[] = {
      {"3 ranges for 4 columns", fan_with({reference_bottom_entry({1, 2, 3})})},
      {"5 ranges for 4 columns", fan_with({reference_bottom_entry({1, 2, 3, 4, 5})})},
      {"a negative range", fan_with({reference_bottom_entry({1, -0.5f, 3, 4})})},
      {"an infinite range", fan_with({reference_bottom_entry({1, 2, inf, 4})})},
  };
  for (const auto& [what, bad] : invalid) {
    SCOPED_TRACE(what);
    expect_rejected_between_valid(bad, FrameRejection::InvalidScan);
  }
}

TEST(WireMetadataConformance, TheEncoderWritesTheBottomAsTheDocumentSays) {
  Scan scan;
  scan.sequence = 9;
  scan.timestamp_s = 1.5;
  scan.width = 3;
  scan.height = 2;
  scan.geometry = FanGeometry{-30.0, 30.0, {}, 0.0, 10.0};
  scan.pixels = {1, 2, 3, 4, 5, 6};
  scan.metadata = {Modality::Sonar, std::nullopt};
  scan.bottom_range_m = {7.25f, std::numeric_limits<float>::quiet_NaN(), 0.5f};
  const std::vector<std::uint8_t> frame = encode_scan(scan);
  // The block ends the frame: 4 + (6 + 1) + (6 + 12) bytes.
  ASSERT_GE(frame.size(), 16u + 29u);
  const std::uint8_t* block = frame.data() + frame.size() - 29;
  EXPECT_EQ(std::vector<std::uint8_t>(block, block + 4),
            (std::vector<std::uint8_t>{2, 0, 2, 0}));  // block version 2, 2 entries
  EXPECT_EQ(std::vector<std::uint8_t>(block + 11, block + 17),
            (std::vector<std::uint8_t>{3, 0, 12, 0, 0, 0}));    // tag 3, length 12
  EXPECT_EQ(std::vector<std::uint8_t>(block + 17, block + 21),  // 7.25 as f32
            (std::vector<std::uint8_t>{0, 0, 0xE8, 0x40}));
  EXPECT_EQ(std::vector<std::uint8_t>(block + 21, block + 25),  // the quiet NaN
            (std::vector<std::uint8_t>{0, 0, 0xC0, 0x7F}));
}

TEST(WireMetadataConformance, TcpUdpAndUsbCarryVersionTwoFramesUnchanged) {
  // 64 × 48 scans; the UDP cut puts the block across a datagram boundary.
  const std::vector<ReferenceScanFields> sent = {
      with_block(cartesian_scan(kCodeU8, 1, 64, 48),
                 {reference_modality_entry(kModalitySonar),
                  reference_db_scale_entry(kQuantitySv, -90, -30)}),
      cartesian_scan(kCodeU16, 2, 64, 48),  // version 1
      with_block(fan_scan(kCodeF32, 3, true, 64, 48),
                 {ReferenceMetadataEntry{40, {9, 9}, std::nullopt},
                  reference_modality_entry(kModalityUltrasound)})};
  const std::vector<ScanMetadata> meant = {kSonarSv, ScanMetadata{},
                                           ScanMetadata{Modality::Ultrasound, std::nullopt}};
  std::vector<std::uint8_t> stream;
  for (const ReferenceScanFields& f : sent) {
    const auto frame = reference_scan_frame(f);
    stream.insert(stream.end(), frame.begin(), frame.end());
  }
  const auto expect_all = [&](const std::vector<Scan>& scans) {
    ASSERT_EQ(scans.size(), sent.size());
    for (std::size_t i = 0; i < sent.size(); ++i) {
      SCOPED_TRACE(fmt::format("scan {}", i));
      expect_scan(scans[i], sent[i], meant[i]);
    }
  };
  {
    SCOPED_TRACE("TCP");
    ScanQueue queue(16);
    TcpScanServer server("127.0.0.1", 0, queue);
    boost::asio::io_context context;
    boost::asio::ip::tcp::socket socket(context);
    socket.connect({boost::asio::ip::make_address("127.0.0.1"), server.port()});
    boost::asio::write(socket, boost::asio::buffer(stream));
    socket.close();
    expect_all(testing::take(queue, sent.size()));
    EXPECT_EQ(server.counters().rejected_total(), 0u);
  }
  {
    SCOPED_TRACE("UDP, 1400-byte datagrams");
    ScanQueue queue(16);
    UdpScanReceiver receiver("127.0.0.1", 0, queue);
    boost::asio::io_context context;
    boost::asio::ip::udp::socket socket(context, {boost::asio::ip::udp::v4(), 0});
    const boost::asio::ip::udp::endpoint to(boost::asio::ip::make_address("127.0.0.1"),
                                            receiver.port());
    for (std::size_t i = 0; i < sent.size(); ++i) {
      ASSERT_TRUE(testing::eventually([&] { return receiver.counters().accepted.load() >= i; }));
      const auto frame = reference_scan_frame(sent[i]);
      for (const auto& datagram : reference_fragments(frame, static_cast<std::uint32_t>(i), 1400)) {
        socket.send_to(boost::asio::buffer(datagram), to);
      }
    }
    expect_all(testing::take(queue, sent.size()));
    EXPECT_EQ(receiver.counters().rejected_total(), 0u);
  }
  {
    SCOPED_TRACE("USB, 512-byte bulk packets");
    ScanQueue queue(16);
    SourceCounters counters;
    UsbBulkStream usb("usb 1234:abcd", queue, counters, {}, {});
    for (std::size_t at = 0; at < stream.size(); at += 512) {
      usb.feed(std::span(stream).subspan(at, std::min<std::size_t>(512, stream.size() - at)));
    }
    usb.end();
    expect_all(testing::take(queue, sent.size()));
    EXPECT_EQ(counters.rejected_total(), 0u);
  }
}

}  // namespace
}  // namespace echoslice::io
