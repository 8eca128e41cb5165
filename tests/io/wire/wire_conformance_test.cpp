// Conformance of the scan decoder and the TCP and UDP sources to docs/protocol.md, checked with
// the reference encoder in tests/support/reference_wire_encoder.hpp (written from the
// document's tables, not from io/wire_protocol): every documented pixel format and geometry
// decodes bit-exact however the stream is cut; undocumented codes, a non-zero reserved field,
// a valid extent with one side zero and a wrong payload size are malformed, with the frames
// around them kept; real loopback sockets deliver reference frames and fragments bit-exact.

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
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <boost/asio.hpp>

#include "clients/source_waits.hpp"
#include "echoslice/io/core/scan.hpp"
#include "echoslice/io/sources/tcp_scan_server.hpp"
#include "echoslice/io/sources/udp_scan_receiver.hpp"
#include "echoslice/io/wire/wire_protocol.hpp"
#include "reference/reference_wire_encoder.hpp"
#include "wire_conformance_support.hpp"

namespace echoslice::io {
namespace {

using testing::reference_fragments;
using testing::reference_scan_frame;
using testing::ReferenceCartesian;
using testing::ReferenceFan;
using testing::ReferenceScanFields;
using namespace conformance;

TEST(WireConformance, TheReferenceEncoderWritesTheDocumentedOffsets) {
  // The reference itself, against the tables' offsets, so that a mistake in it is not
  // mistaken for one in the decoder.
  ReferenceScanFields f = cartesian_scan(kCodeU16, 0, 2, 1);
  f.pixels = {0x34, 0x12, 0x78, 0x56};
  const std::vector<std::uint8_t> frame = reference_scan_frame(f);
  ASSERT_EQ(frame.size(), 16u + 8 + 8 + 128 + 4 + 8 + 16 + 32 + 8 + 4);
  const std::vector<std::uint8_t> header(frame.begin(), frame.begin() + 12);
  const std::uint32_t body_bytes = static_cast<std::uint32_t>(frame.size() - 16);
  EXPECT_EQ(header, (std::vector<std::uint8_t>{0x45, 0x53, 0x4C, 0x43, 1, 0, 1, 0,
                                               static_cast<std::uint8_t>(body_bytes), 0, 0, 0}));
  const std::uint8_t* body = frame.data() + 16;
  EXPECT_EQ(body[0], 0x08);  // sequence, least significant byte first
  EXPECT_EQ(body[7], 0x01);
  EXPECT_EQ(body[144], kCodeU16);  // pixel format after 8 + 8 + 128 bytes
  EXPECT_EQ(body[145], 0);         // Cartesian
  EXPECT_EQ(body[148], 2);         // width
  EXPECT_EQ(body[152], 1);         // height
  EXPECT_EQ(body[204], 4);         // payload size after the 32-byte Cartesian block
  EXPECT_EQ(std::vector<std::uint8_t>(body + 212, body + 216), f.pixels);

  const auto datagrams = reference_fragments(frame, 0x0A0B0C0Du, 28 + 100);
  ASSERT_EQ(datagrams.size(), 3u);
  EXPECT_EQ(std::vector<std::uint8_t>(datagrams[2].begin(), datagrams[2].begin() + 28),
            (std::vector<std::uint8_t>{
                0x45, 0x53, 0x4C, 0x55, 1,    0, 0,
                0,    0x0D, 0x0C, 0x0B, 0x0A, 2, 0,
                0,    0,    3,    0,    0,    0, static_cast<std::uint8_t>(frame.size()),
                0,    0,    0,    200,  0,    0, 0}));
  EXPECT_EQ(datagrams[2].size(), 28 + frame.size() - 200);
}

TEST(WireConformance, DocumentedU8U16F32CodesDecodeBitExact) {
  for (std::uint8_t code : {kCodeU8, kCodeU16, kCodeF32}) {
    SCOPED_TRACE(fmt::format("pixel format code {}", code));
    Stream stream;
    stream.scan(cartesian_scan(code, 1));
    expect_stream_decodes(stream);
  }
}

TEST(WireConformance, AFanWithoutPerBeamAnglesDecodesEveryField) {
  for (std::uint8_t code : {kCodeU8, kCodeU16, kCodeF32}) {
    SCOPED_TRACE(fmt::format("pixel format code {}", code));
    Stream stream;
    stream.scan(fan_scan(code, 1, false));
    expect_stream_decodes(stream);
  }
}

TEST(WireConformance, AFanWithOneAnglePerColumnDecodesEveryField) {
  for (std::uint8_t code : {kCodeU8, kCodeU16, kCodeF32}) {
    SCOPED_TRACE(fmt::format("pixel format code {}", code));
    Stream stream;
    stream.scan(fan_scan(code, 1, true));
    expect_stream_decodes(stream);
  }
}

TEST(WireConformance, UndocumentedPixelFormatCodesAreMalformed) {
  for (std::uint8_t code : {std::uint8_t{3}, std::uint8_t{7}, std::uint8_t{255}}) {
    SCOPED_TRACE(fmt::format("pixel format code {}", code));
    // Pixels of four bytes, finite as f32: a decoder that read code 3 as f32 (codes 1, 2, 3)
    // would find nothing else wrong with the frame.
    ReferenceScanFields bad = cartesian_scan(kCodeF32, 2);
    bad.pixel_format_code = code;
    expect_rejected_between_valid(bad, FrameRejection::Malformed);
  }
}

TEST(WireConformance, AnUndocumentedGeometryCodeIsMalformed) {
  for (std::uint8_t code : {std::uint8_t{2}, std::uint8_t{255}}) {
    SCOPED_TRACE(fmt::format("geometry code {}", code));
    ReferenceScanFields bad = cartesian_scan(kCodeU8, 2);
    bad.geometry_code = code;
    expect_rejected_between_valid(bad, FrameRejection::Malformed);
  }
}

TEST(WireConformance, ANonZeroReservedFieldIsMalformed) {
  for (std::uint16_t reserved : {std::uint16_t{1}, std::uint16_t{0x0100}, std::uint16_t{0xffff}}) {
    SCOPED_TRACE(fmt::format("reserved {:#06x}", reserved));
    ReferenceScanFields bad = cartesian_scan(kCodeU8, 2);
    bad.reserved = reserved;
    expect_rejected_between_valid(bad, FrameRejection::Malformed);
  }
}

TEST(WireConformance, AValidExtentRectangleDecodesAsSent) {
  // 16 × 12 images; the all-zero extent (the whole image) is every other test's.
  for (const std::array<std::uint32_t, 4>& extent :
       {std::array<std::uint32_t, 4>{3, 2, 10, 7}, std::array<std::uint32_t, 4>{0, 0, 5, 4},
        std::array<std::uint32_t, 4>{15, 11, 1, 1}}) {
    SCOPED_TRACE(fmt::format("extent {}, {}, {} × {}", extent[0], extent[1], extent[2], extent[3]));
    ReferenceScanFields f = cartesian_scan(kCodeU16, 1);
    f.valid_extent = extent;
    Stream stream;
    stream.scan(f);
    expect_stream_decodes(stream);
  }
}

TEST(WireConformance, AValidExtentWithOneSideZeroIsMalformed) {
  for (const std::array<std::uint32_t, 4>& extent :
       {std::array<std::uint32_t, 4>{2, 1, 0, 3}, std::array<std::uint32_t, 4>{2, 1, 3, 0},
        std::array<std::uint32_t, 4>{0, 0, 0, 3}, std::array<std::uint32_t, 4>{0, 0, 3, 0}}) {
    SCOPED_TRACE(fmt::format("extent {}, {}, {} × {}", extent[0], extent[1], extent[2], extent[3]));
    ReferenceScanFields bad = cartesian_scan(kCodeU8, 2);
    bad.valid_extent = extent;
    expect_rejected_between_valid(bad, FrameRejection::Malformed);
  }
}

TEST(WireConformance, APayloadSizeOtherThanWidthTimesHeightTimesBytesPerPixelIsMalformed) {
  {
    SCOPED_TRACE("payload size one more than the pixels that follow");
    ReferenceScanFields bad = cartesian_scan(kCodeU16, 2);
    bad.payload_size = bad.pixels.size() + 1;
    expect_rejected_between_valid(bad, FrameRejection::Malformed);
  }
  {
    SCOPED_TRACE("payload size and pixels one pixel short of 16 × 12 u16");
    ReferenceScanFields bad = cartesian_scan(kCodeU16, 2);
    bad.pixels.pop_back();  // (not resize(size - 2): GCC 12 at -O1 warns of a wrap)
    bad.pixels.pop_back();
    expect_rejected_between_valid(bad, FrameRejection::Malformed);
  }
}

TEST(WireConformance, ABeamAngleCountOtherThanZeroOrWidthIsAnInvalidScan) {
  // B is "0 or width"; the document: another count is invalid_scan (the body parses; the scan
  // fails validation).
  ReferenceScanFields bad = fan_scan(kCodeU8, 2, true);
  std::get<ReferenceFan>(bad.geometry).beam_angles_deg.resize(3);
  Stream stream;
  stream.scan(cartesian_scan(kCodeU16, 1));
  const std::uint64_t bad_offset = stream.bytes.size();
  stream.append(reference_scan_frame(bad));
  stream.scan(cartesian_scan(kCodeU8, 3));
  for (std::size_t piece : kPieceSizes) {
    const std::vector<DecodeEvent> events = decode(stream.bytes, piece);
    ASSERT_EQ(events.size(), 3u);
    ASSERT_TRUE(std::holds_alternative<DecodedScan>(events[0])) << describe(events[0]);
    const auto* rejected = std::get_if<Rejected>(&events[1]);
    ASSERT_NE(rejected, nullptr) << describe(events[1]);
    EXPECT_EQ(rejected->reason, FrameRejection::InvalidScan) << describe(events[1]);
    EXPECT_EQ(rejected->stream_offset, bad_offset);
    ASSERT_TRUE(std::holds_alternative<DecodedScan>(events[2])) << describe(events[2]);
    expect_scan(std::get<DecodedScan>(events[2]).scan, cartesian_scan(kCodeU8, 3));
  }
}

TEST(WireConformance, EveryValidFrameAroundRejectedOnesIsDecoded) {
  auto with = [](ReferenceScanFields f, auto change) {
    change(f);
    return f;
  };
  Stream stream;
  stream.scan(cartesian_scan(kCodeU8, 1))
      .rejected(with(cartesian_scan(kCodeF32, 2), [](auto& f) { f.pixel_format_code = 3; }),
                FrameRejection::Malformed)
      .scan(cartesian_scan(kCodeU16, 3))
      .rejected(with(cartesian_scan(kCodeU16, 4), [](auto& f) { f.reserved = 1; }),
                FrameRejection::Malformed)
      .scan(cartesian_scan(kCodeF32, 5))
      .rejected(with(cartesian_scan(kCodeU8, 6),
                     [](auto& f) {
                       f.valid_extent = {1, 1, 0, 3};
                     }),
                FrameRejection::Malformed)
      .scan(fan_scan(kCodeU16, 7, false))
      .rejected(with(cartesian_scan(kCodeU8, 8), [](auto& f) { f.geometry_code = 2; }),
                FrameRejection::Malformed)
      .scan(fan_scan(kCodeF32, 9, true))
      .rejected(with(cartesian_scan(kCodeU8, 10), [](auto& f) { f.pixel_format_code = 255; }),
                FrameRejection::Malformed)
      .scan(with(cartesian_scan(kCodeU8, 11), [](auto& f) {
        f.valid_extent = {4, 3, 8, 6};
      }));
  expect_stream_decodes(stream);
}

// The scans the socket tests send: each documented pixel format, and both kinds of fan.
std::vector<ReferenceScanFields> socket_scans(std::uint32_t width, std::uint32_t height,
                                              std::uint64_t first = 1) {
  return {cartesian_scan(kCodeU8, first, width, height),
          cartesian_scan(kCodeU16, first + 1, width, height),
          cartesian_scan(kCodeF32, first + 2, width, height),
          fan_scan(kCodeU16, first + 3, false, width, height),
          fan_scan(kCodeF32, first + 4, true, width, height)};
}

TEST(WireConformance, ATcpScanServerTakesReferenceFramesBitExact) {
  using boost::asio::ip::tcp;
  ScanQueue queue(16);
  testing::Reports reports;
  TcpScanServer server("127.0.0.1", 0, queue, {}, reports.callback());
  const std::vector<ReferenceScanFields> sent = socket_scans(16, 12);
  std::vector<std::uint8_t> stream;
  for (std::size_t i = 0; i < sent.size(); ++i) {
    const auto frame = reference_scan_frame(sent[i]);
    stream.insert(stream.end(), frame.begin(), frame.end());
    if (i == 1) {
      // An undocumented code between two scans: counted, the connection kept.
      ReferenceScanFields bad = cartesian_scan(kCodeF32, 99);
      bad.pixel_format_code = 3;
      const auto bad_frame = reference_scan_frame(bad);
      stream.insert(stream.end(), bad_frame.begin(), bad_frame.end());
    }
  }
  boost::asio::io_context context;
  tcp::socket socket(context);
  socket.connect(tcp::endpoint(boost::asio::ip::make_address("127.0.0.1"), server.port()));
  boost::asio::write(socket, boost::asio::buffer(stream));
  socket.close();

  const std::vector<Scan> scans = testing::take(queue, sent.size());
  ASSERT_EQ(scans.size(), sent.size());
  for (std::size_t i = 0; i < sent.size(); ++i) {
    SCOPED_TRACE(fmt::format("scan {}", i));
    expect_scan(scans[i], sent[i]);
  }
  ASSERT_TRUE(testing::eventually([&] { return server.counters().rejected_total() == 1; }));
  EXPECT_EQ(server.counters().rejected_for(FrameRejection::Malformed), 1u);
  EXPECT_EQ(server.counters().accepted.load(), sent.size());
  EXPECT_EQ(server.counters().bytes.load(), stream.size());
  for (const Rejected& r : reports.get())
    EXPECT_EQ(r.reason, FrameRejection::Malformed) << r.message;
}

TEST(WireConformance, AUdpScanReceiverReassemblesReferenceFragmentsBitExact) {
  using boost::asio::ip::udp;
  ScanQueue queue(16);
  UdpScanReceiver receiver("127.0.0.1", 0, queue);
  boost::asio::io_context context;
  udp::socket socket(context, udp::endpoint(udp::v4(), 0));
  const udp::endpoint to(boost::asio::ip::make_address("127.0.0.1"), receiver.port());

  // 64 × 48 scans: first cut into 1400-byte datagrams (several a scan), then one datagram a
  // frame. Scan ids start near the top of u32 and wrap, as the document allows.
  std::vector<ReferenceScanFields> sent = socket_scans(64, 48, 1);
  const std::size_t lan_cut = sent.size();
  for (ReferenceScanFields& f : socket_scans(64, 48, 1 + lan_cut)) sent.push_back(std::move(f));
  std::uint32_t scan_id = 0xfffffffeu;
  std::uint64_t bytes_sent = 0;
  for (std::size_t i = 0; i < sent.size(); ++i) {
    const auto frame = reference_scan_frame(sent[i]);
    const bool lan = i < lan_cut;
    const auto datagrams = reference_fragments(frame, scan_id++, lan ? 1400 : frame.size() + 28);
    if (lan) {
      ASSERT_GT(datagrams.size(), 1u);
    } else {
      ASSERT_EQ(datagrams.size(), 1u);
    }
    // One scan in flight at a time: the kernel's receive buffer must not decide the test.
    ASSERT_TRUE(testing::eventually([&] { return receiver.counters().accepted.load() >= i; }))
        << "scan " << i - 1 << " never arrived";
    for (const auto& datagram : datagrams) {
      socket.send_to(boost::asio::buffer(datagram), to);
      bytes_sent += datagram.size();
    }
  }

  const std::vector<Scan> scans = testing::take(queue, sent.size());
  ASSERT_EQ(scans.size(), sent.size());
  for (std::size_t i = 0; i < scans.size(); ++i) {
    SCOPED_TRACE(fmt::format("scan {} ({})", i,
                             i < lan_cut ? "1400-byte datagrams" : "one datagram a frame"));
    expect_scan(scans[i], sent[i]);
  }
  EXPECT_EQ(receiver.counters().accepted.load(), sent.size());
  EXPECT_EQ(receiver.counters().rejected_total(), 0u);
  EXPECT_EQ(receiver.counters().bytes.load(), bytes_sent);
}

}  // namespace
}  // namespace echoslice::io
