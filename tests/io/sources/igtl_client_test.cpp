// The OpenIGTLink source against a server made with the same library (igtl::ServerSocket) on
// loopback, sending the frames of the spine phantom sweep as PlusServer packs them. Scans
// arrive in order, bit-exact, posed as the PLUS sequence reader poses the same frames; poses
// from TRANSFORM messages; a server that starts late, one that drops the connection inside a
// message and comes back; a corrupt CRC and a 3D image counted with the next frame kept.

#include <bit>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstring>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <igtlImageMessage.h>
#include <igtlServerSocket.h>
#include <igtlStatusMessage.h>
#include <igtlTransformMessage.h>
#include <igtl_image.h>
#include <sys/socket.h>
#include <glm/mat4x4.hpp>

#include "clients/igtl_test_server.hpp"
#include "clients/source_waits.hpp"
#include "echoslice/io/recordings/plus_calibration.hpp"
#include "echoslice/io/recordings/plus_sequence.hpp"
#include "echoslice/io/sources/igtl_client.hpp"
#include "fixtures/shared_data.hpp"

namespace echoslice::io {
namespace {

using testing::shared_data_dir;

using namespace testing::igtl_server;

using testing::eventually;
using testing::take;

IgtlClientOptions options_for(std::uint16_t port) {
  IgtlClientOptions options;
  options.port = port;
  options.reconnect_interval = std::chrono::milliseconds(50);
  return options;
}

using testing::Reports;

// The IGTL matrix and spacing are float32 (24-bit mantissa, ~6e-8 relative) while the PLUS
// reader computes in double from the file's text: after the client's double arithmetic each
// pose element agrees to a few float ulps (measured: rotation within 1.7e-8, translation within
// 8e-9 m on these frames). 1e-6 · max(1, |expected|): an absolute 1e-6 for the
// rotation's unit-scale elements, 1 µm-ish for translations of tenths of a metre.
void expect_same_scan(const Scan& actual, const Scan& expected, std::size_t index) {
  EXPECT_EQ(actual.width, expected.width) << "frame " << index;
  EXPECT_EQ(actual.height, expected.height) << "frame " << index;
  EXPECT_EQ(actual.pixel_format, expected.pixel_format) << "frame " << index;
  EXPECT_TRUE(actual.pixels == expected.pixels) << "frame " << index << ": pixels differ";
  // igtl time stamps hold nanoseconds as a 32-bit fraction of a second: ±2 ns after the trip.
  EXPECT_NEAR(actual.timestamp_s, expected.timestamp_s, 1e-6) << "frame " << index;
  for (int i = 0; i < 16; ++i) {
    const double e = pose_element(expected.pose, i);
    EXPECT_NEAR(pose_element(actual.pose, i), e, 1e-6 * std::max(1.0, std::abs(e)))
        << "frame " << index << " pose[" << i << "]";
  }
  const auto& a = std::get<CartesianGeometry>(actual.geometry);
  const auto& g = std::get<CartesianGeometry>(expected.geometry);
  // The reader takes the pixel scale from the calibration alone; the stream has only
  // ImageToReference, whose column lengths also carry the rounding of the file's six-digit
  // tracker matrices (about 1e-6 relative on some of these frames): 5e-6 relative.
  for (int k = 0; k < 2; ++k) {
    EXPECT_NEAR(a.spacing_m[k], g.spacing_m[k], 5e-6 * g.spacing_m[k]) << "frame " << index;
    EXPECT_NEAR(a.origin_m[k], g.origin_m[k], 5e-6 * std::abs(g.origin_m[k])) << "frame " << index;
  }
}

class IgtlClient : public ::testing::Test {
 protected:
  // A client that ends its connection mid-send must not kill the test with SIGPIPE.
  static void SetUpTestSuite() { std::signal(SIGPIPE, SIG_IGN); }
};

TEST_F(IgtlClient, DeliversThePlusFramesInOrderBitExactPosedAsThePlusReaderPosesThem) {
  REQUIRE_SPINE();
  const auto& frames = spine_frames();
  TestServer server;
  ASSERT_TRUE(server.ok());
  ScanQueue queue(64);
  IgtlClientOptions options = options_for(server.port());
  options.valid_extent = frames[0].scan.valid_extent;
  IgtlScanClient client(options, queue);
  igtl::ClientSocket::Pointer connection = server.accept();
  ASSERT_TRUE(connection.IsNotNull());
  for (const Frame& frame : frames) send(*connection, *image_message(frame));
  const std::vector<Scan> scans = take(queue, kFrames);
  ASSERT_EQ(scans.size(), kFrames);
  for (std::size_t i = 0; i < kFrames; ++i) {
    EXPECT_EQ(scans[i].sequence, i);
    EXPECT_EQ(scans[i].valid_extent, frames[i].scan.valid_extent);
    // The default for IMAGE messages, which say nothing of it: ultrasound, no dB.
    EXPECT_EQ(scans[i].metadata, (ScanMetadata{Modality::Ultrasound, std::nullopt}));
    expect_same_scan(scans[i], frames[i].scan, i);
  }
  EXPECT_EQ(client.counters().accepted.load(), kFrames);
  EXPECT_EQ(client.counters().rejected_total(), 0u);
  EXPECT_EQ(client.counters().connections.load(), 1u);
  EXPECT_TRUE(client.connected());
  EXPECT_EQ(client.state(), fmt::format("connected to 127.0.0.1:{}", server.port()));
}

TEST_F(IgtlClient, PosesImagesFromTheNewestTransformMessageAtOrBeforeThem) {
  REQUIRE_SPINE();
  const auto& frames = spine_frames();
  TestServer server;
  ASSERT_TRUE(server.ok());
  ScanQueue queue(64);
  Reports reports;
  IgtlClientOptions options = options_for(server.port());
  options.transform_device = "ImageToReference";
  IgtlScanClient client(options, queue, reports.callback());
  igtl::ClientSocket::Pointer connection = server.accept();
  ASSERT_TRUE(connection.IsNotNull());
  // An image before any transform has no pose.
  send(*connection, *image_message(frames[0], false));
  for (const Frame& frame : frames) {
    // Transforms of another tool, and one stamped after the image, must not pose it.
    send(*connection,
         *transform_message(glm::dmat4(1.0), frame.scan.timestamp_s, "StylusToReference"));
    send(*connection, *transform_message(frame.image_to_reference_mm, frame.scan.timestamp_s,
                                         "ImageToReference"));
    send(*connection,
         *transform_message(glm::dmat4(2.0), frame.scan.timestamp_s + 1e-3, "ImageToReference"));
    send(*connection, *image_message(frame, false));
  }
  const std::vector<Scan> scans = take(queue, kFrames);
  ASSERT_EQ(scans.size(), kFrames);
  for (std::size_t i = 0; i < kFrames; ++i) expect_same_scan(scans[i], frames[i].scan, i);
  const auto rejected = reports.get();
  ASSERT_EQ(rejected.size(), 1u);
  EXPECT_EQ(rejected[0].reason, FrameRejection::InvalidScan);
  EXPECT_NE(rejected[0].message.find("no TRANSFORM of device \"ImageToReference\""),
            std::string::npos)
      << rejected[0].message;
  EXPECT_EQ(client.messages_skipped(), kFrames);  // the stylus transforms
}

TEST_F(IgtlClient, ConnectsToAServerThatStartsAfterIt) {
  REQUIRE_SPINE();
  std::uint16_t port = 0;
  {
    TestServer probe;  // a port nobody listens on once it closes
    ASSERT_TRUE(probe.ok());
    port = probe.port();
  }
  ScanQueue queue(64);
  IgtlScanClient client(options_for(port), queue);
  ASSERT_TRUE(eventually([&] { return !client.last_error().empty(); }));
  EXPECT_EQ(client.state(), fmt::format("connecting to 127.0.0.1:{}", port));
  EXPECT_NE(client.last_error().find(fmt::format("cannot connect to 127.0.0.1:{}", port)),
            std::string::npos)
      << client.last_error();
  TestServer server(port);
  ASSERT_TRUE(server.ok());
  igtl::ClientSocket::Pointer connection = server.accept();
  ASSERT_TRUE(connection.IsNotNull());
  for (std::size_t i = 0; i < 3; ++i) send(*connection, *image_message(spine_frames()[i]));
  const std::vector<Scan> scans = take(queue, 3);
  ASSERT_EQ(scans.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) expect_same_scan(scans[i], spine_frames()[i].scan, i);
  EXPECT_EQ(client.counters().connections.load(), 1u);
}

TEST_F(IgtlClient, ReconnectsWhenTheServerDropsInsideAMessageAndComesBack) {
  REQUIRE_SPINE();
  const auto& frames = spine_frames();
  ScanQueue queue(64);
  Reports reports;
  std::uint16_t port = 0;
  std::unique_ptr<IgtlScanClient> client;
  {
    TestServer server;
    ASSERT_TRUE(server.ok());
    port = server.port();
    client = std::make_unique<IgtlScanClient>(options_for(port), queue, reports.callback());
    igtl::ClientSocket::Pointer connection = server.accept();
    ASSERT_TRUE(connection.IsNotNull());
    for (std::size_t i = 0; i < 10; ++i) send(*connection, *image_message(frames[i]));
    // Frame 10 is cut short: its header and part of the body, then the server goes away.
    auto cut = image_message(frames[10]);
    ASSERT_EQ(connection->Send(cut->GetPackPointer(), cut->GetPackSize() / 2), 1);
    connection->CloseSocket();
  }
  ASSERT_TRUE(eventually([&] { return !client->connected(); }));
  TestServer again(port);
  ASSERT_TRUE(again.ok()) << "cannot listen on port " << port << " again";
  igtl::ClientSocket::Pointer connection = again.accept();
  ASSERT_TRUE(connection.IsNotNull());
  for (std::size_t i = 10; i < kFrames; ++i) send(*connection, *image_message(frames[i]));
  const std::vector<Scan> scans = take(queue, kFrames);
  ASSERT_EQ(scans.size(), kFrames);
  for (std::size_t i = 0; i < kFrames; ++i) {
    EXPECT_EQ(scans[i].sequence, i);
    expect_same_scan(scans[i], frames[i].scan, i);
  }
  EXPECT_EQ(client->counters().connections.load(), 2u);
  EXPECT_EQ(client->counters().rejected_for(FrameRejection::Truncated), 1u);
  const auto rejected = reports.get();
  ASSERT_EQ(rejected.size(), 1u);
  EXPECT_NE(rejected[0].message.find("IMAGE message of device \"Image_Reference\""),
            std::string::npos)
      << rejected[0].message;
}

TEST_F(IgtlClient, ACorruptCrcIsCountedNamingDeviceAndTimeAndTheNextFrameIsTaken) {
  REQUIRE_SPINE();
  const auto& frames = spine_frames();
  TestServer server;
  ASSERT_TRUE(server.ok());
  ScanQueue queue(64);
  Reports reports;
  IgtlScanClient client(options_for(server.port()), queue, reports.callback());
  igtl::ClientSocket::Pointer connection = server.accept();
  ASSERT_TRUE(connection.IsNotNull());
  send(*connection, *image_message(frames[0]));
  auto corrupt = image_message(frames[1]);
  static_cast<unsigned char*>(corrupt->GetPackBodyPointer())[IGTL_IMAGE_HEADER_SIZE + 1000] ^= 1;
  send(*connection, *corrupt);
  send(*connection, *image_message(frames[2]));
  const std::vector<Scan> scans = take(queue, 2);
  ASSERT_EQ(scans.size(), 2u);
  expect_same_scan(scans[0], frames[0].scan, 0);
  expect_same_scan(scans[1], frames[2].scan, 2);
  EXPECT_EQ(scans[1].sequence, 1u);  // the source's numbering has no gap
  EXPECT_EQ(client.counters().rejected_for(FrameRejection::Unreadable), 1u);
  const auto rejected = reports.get();
  ASSERT_EQ(rejected.size(), 1u);
  const std::string& message = rejected[0].message;
  EXPECT_NE(message.find("device \"Image_Reference\""), std::string::npos) << message;
  EXPECT_NE(message.find(fmt::format("stamped {:.6f} s", frames[1].scan.timestamp_s)),
            std::string::npos)
      << message;
  EXPECT_NE(message.find("CRC-64"), std::string::npos) << message;
  EXPECT_EQ(client.last_error(), message);
}

TEST_F(IgtlClient, RejectsA3dImageAndTakesTheNextFrame) {
  REQUIRE_SPINE();
  const auto& frames = spine_frames();
  TestServer server;
  ASSERT_TRUE(server.ok());
  ScanQueue queue(64);
  Reports reports;
  IgtlScanClient client(options_for(server.port()), queue, reports.callback());
  igtl::ClientSocket::Pointer connection = server.accept();
  ASSERT_TRUE(connection.IsNotNull());
  igtl::ImageMessage::Pointer volume = igtl::ImageMessage::New();
  volume->SetDeviceName("Image_Reference");
  volume->SetDimensions(16, 12, 3);
  volume->SetScalarType(igtl::ImageMessage::TYPE_UINT8);
  volume->AllocateScalars();
  std::memset(volume->GetScalarPointer(), 7, static_cast<std::size_t>(volume->GetImageSize()));
  igtl::TimeStamp::Pointer ts = stamp(5.0);
  volume->SetTimeStamp(ts);
  volume->Pack();
  send(*connection, *volume);
  send(*connection, *image_message(frames[0]));
  const std::vector<Scan> scans = take(queue, 1);
  ASSERT_EQ(scans.size(), 1u);
  expect_same_scan(scans[0], frames[0].scan, 0);
  EXPECT_EQ(client.counters().rejected_for(FrameRejection::Unreadable), 1u);
  const auto rejected = reports.get();
  ASSERT_EQ(rejected.size(), 1u);
  EXPECT_NE(rejected[0].message.find("a 3D image of 16 × 12 × 3"), std::string::npos)
      << rejected[0].message;
  EXPECT_NE(rejected[0].message.find("stamped 5.000000 s"), std::string::npos)
      << rejected[0].message;
}

TEST_F(IgtlClient, AVersion2HeaderIsUnreadableAndSkippedByItsLength) {
  REQUIRE_SPINE();
  const auto& frames = spine_frames();
  TestServer server;
  ASSERT_TRUE(server.ok());
  ScanQueue queue(64);
  Reports reports;
  IgtlScanClient client(options_for(server.port()), queue, reports.callback());
  igtl::ClientSocket::Pointer connection = server.accept();
  ASSERT_TRUE(connection.IsNotNull());
  auto newer = image_message(frames[0]);
  static_cast<unsigned char*>(newer->GetPackPointer())[1] = 2;  // u16 version, big-endian
  send(*connection, *newer);
  send(*connection, *image_message(frames[1]));
  const std::vector<Scan> scans = take(queue, 1);
  ASSERT_EQ(scans.size(), 1u);
  expect_same_scan(scans[0], frames[1].scan, 1);
  const auto rejected = reports.get();
  ASSERT_EQ(rejected.size(), 1u);
  EXPECT_EQ(rejected[0].reason, FrameRejection::Unreadable);
  EXPECT_NE(rejected[0].message.find("header version 2"), std::string::npos) << rejected[0].message;
}

TEST_F(IgtlClient, AMessageBeyondTheSizeLimitDropsTheConnectionWhichIsMadeAgain) {
  REQUIRE_SPINE();
  const auto& frames = spine_frames();
  TestServer server;
  ASSERT_TRUE(server.ok());
  ScanQueue queue(64);
  IgtlClientOptions options = options_for(server.port());
  options.max_message_bytes = 1000;  // an 820 × 616 frame is beyond it
  IgtlScanClient client(options, queue);
  igtl::ClientSocket::Pointer first = server.accept();
  ASSERT_TRUE(first.IsNotNull());
  // The client may close before all of it is sent: the result of the send does not matter.
  auto big = image_message(frames[0]);
  first->Send(big->GetPackPointer(), big->GetPackSize());
  igtl::ClientSocket::Pointer second = server.accept();
  ASSERT_TRUE(second.IsNotNull()) << "the client did not connect again";
  EXPECT_EQ(client.counters().rejected_for(FrameRejection::Unreadable), 1u);
  EXPECT_NE(client.last_error().find("beyond the limit of 1000"), std::string::npos)
      << client.last_error();
  EXPECT_TRUE(eventually([&] { return client.counters().connections.load() == 2u; }));
}

TEST_F(IgtlClient, AnImageWithZeroSpacingIsAnInvalidScanNamingTheSpacing) {
  TestServer server;
  ASSERT_TRUE(server.ok());
  ScanQueue queue(4);
  Reports reports;
  IgtlScanClient client(options_for(server.port()), queue, reports.callback());
  igtl::ClientSocket::Pointer connection = server.accept();
  ASSERT_TRUE(connection.IsNotNull());
  igtl::ImageMessage::Pointer m = igtl::ImageMessage::New();  // spacing left at 0
  m->SetDeviceName("Image_Reference");
  m->SetDimensions(8, 6, 1);
  m->SetScalarType(igtl::ImageMessage::TYPE_UINT8);
  m->AllocateScalars();
  std::memset(m->GetScalarPointer(), 1, static_cast<std::size_t>(m->GetImageSize()));
  m->Pack();
  send(*connection, *m);
  ASSERT_TRUE(eventually([&] { return client.counters().rejected_total() == 1u; }));
  EXPECT_EQ(client.counters().rejected_for(FrameRejection::InvalidScan), 1u);
  const auto rejected = reports.get();
  ASSERT_EQ(rejected.size(), 1u);
  EXPECT_NE(rejected[0].message.find("pixel spacing 0 × 0 mm from the IMAGE matrix"),
            std::string::npos)
      << rejected[0].message;
}

TEST_F(IgtlClient, SkipsOtherMessageTypesAndImagesOfOtherDevices) {
  REQUIRE_SPINE();
  const auto& frames = spine_frames();
  TestServer server;
  ASSERT_TRUE(server.ok());
  ScanQueue queue(64);
  IgtlScanClient client(options_for(server.port()), queue);
  igtl::ClientSocket::Pointer connection = server.accept();
  ASSERT_TRUE(connection.IsNotNull());
  igtl::StatusMessage::Pointer status = igtl::StatusMessage::New();
  status->SetDeviceName("Server");
  status->SetCode(igtl::StatusMessage::STATUS_OK);
  status->SetStatusString("all well");
  status->Pack();
  send(*connection, *status);
  send(*connection, *image_message(frames[0], true, "Video_Reference"));
  send(*connection, *transform_message(glm::dmat4(1.0), 1.0, "ProbeToReference"));
  send(*connection, *image_message(frames[1]));
  const std::vector<Scan> scans = take(queue, 1);
  ASSERT_EQ(scans.size(), 1u);
  expect_same_scan(scans[0], frames[1].scan, 1);
  EXPECT_EQ(client.messages_skipped(), 3u);
  EXPECT_EQ(client.counters().rejected_total(), 0u);
}

// No shared data: a 4 × 3 image with unit normals, spacing 0.5 × 0.25 mm and its centre at
// (10, 20, 30) mm. OpenIGTLink's origin is the image centre, 1.5 and 1 pixels from pixel
// (0, 0)'s centre, so that centre lies at (9.25, 19.75, 30) mm.
TEST_F(IgtlClient, ReadsBigEndianU16AndF32ImagesWithTheCentreAsOrigin) {
  TestServer server;
  ASSERT_TRUE(server.ok());
  ScanQueue queue(8);
  IgtlClientOptions options = options_for(server.port());
  options.image_device = "";  // any
  options.modality = Modality::Other;
  IgtlScanClient client(options, queue);
  igtl::ClientSocket::Pointer connection = server.accept();
  ASSERT_TRUE(connection.IsNotNull());
  const std::uint16_t u16[12] = {0, 1, 2, 3, 256, 257, 1000, 4095, 40000, 65535, 7, 8};
  const float f32[12] = {0.0f,  0.5f, 1.0f, 0.25f, 0.125f, 1e-3f,
                         0.75f, 0.3f, 0.9f, 0.1f,  0.2f,   0.6f};
  for (int type : {igtl::ImageMessage::TYPE_UINT16, igtl::ImageMessage::TYPE_FLOAT32}) {
    igtl::ImageMessage::Pointer m = igtl::ImageMessage::New();
    m->SetDeviceName(type == igtl::ImageMessage::TYPE_UINT16 ? "Probe_A" : "Probe_B");
    m->SetDimensions(4, 3, 1);
    m->SetSpacing(0.5f, 0.25f, 1.0f);
    m->SetOrigin(10.0f, 20.0f, 30.0f);
    m->SetScalarType(type);
    m->SetEndian(igtl::ImageMessage::ENDIAN_BIG);
    m->AllocateScalars();
    auto* out = static_cast<unsigned char*>(m->GetScalarPointer());
    for (int i = 0; i < 12; ++i) {
      if (type == igtl::ImageMessage::TYPE_UINT16) {
        out[2 * i] = static_cast<unsigned char>(u16[i] >> 8);
        out[2 * i + 1] = static_cast<unsigned char>(u16[i] & 0xff);
      } else {
        const auto bits = std::bit_cast<std::uint32_t>(f32[i]);
        for (int b = 0; b < 4; ++b)
          out[4 * i + b] = static_cast<unsigned char>(bits >> (24 - 8 * b));
      }
    }
    igtl::TimeStamp::Pointer ts = stamp(static_cast<double>(type));
    m->SetTimeStamp(ts);
    m->Pack();
    send(*connection, *m);
  }
  const std::vector<Scan> scans = take(queue, 2);
  ASSERT_EQ(scans.size(), 2u);
  EXPECT_EQ(scans[0].pixel_format, PixelFormat::U16);
  EXPECT_EQ(scans[1].pixel_format, PixelFormat::F32);
  std::vector<std::uint8_t> expected_u16(sizeof(u16));
  std::memcpy(expected_u16.data(), u16, sizeof(u16));
  std::vector<std::uint8_t> expected_f32(sizeof(f32));
  std::memcpy(expected_f32.data(), f32, sizeof(f32));
  EXPECT_EQ(scans[0].pixels, expected_u16);
  EXPECT_EQ(scans[1].pixels, expected_f32);
  for (const Scan& scan : scans) {
    EXPECT_EQ(scan.metadata, (ScanMetadata{Modality::Other, std::nullopt}));  // as configured
    // float32 on the wire: 0.5, 0.25 and the centre are exact; the subtraction is in double.
    const auto& g = std::get<CartesianGeometry>(scan.geometry);
    EXPECT_DOUBLE_EQ(g.spacing_m[0], 0.5e-3);
    EXPECT_DOUBLE_EQ(g.spacing_m[1], 0.25e-3);
    EXPECT_DOUBLE_EQ(g.origin_m[0], -0.25e-3);
    EXPECT_DOUBLE_EQ(g.origin_m[1], -0.125e-3);
    EXPECT_DOUBLE_EQ(pose_element(scan.pose, 3), 9.25e-3);
    EXPECT_DOUBLE_EQ(pose_element(scan.pose, 7), 19.75e-3);
    EXPECT_DOUBLE_EQ(pose_element(scan.pose, 11), 30e-3);
    for (int i : {0, 5, 10, 15}) EXPECT_DOUBLE_EQ(pose_element(scan.pose, i), 1.0);
  }
}

TEST_F(IgtlClient, StopReturnsPromptlyWhileBlockedInAReceive) {
  TestServer server;
  ASSERT_TRUE(server.ok());
  ScanQueue queue(4);
  IgtlScanClient client(options_for(server.port()), queue);
  igtl::ClientSocket::Pointer connection = server.accept();  // and then silence
  ASSERT_TRUE(connection.IsNotNull());
  ASSERT_TRUE(eventually([&] { return client.connected(); }));
  const auto start = std::chrono::steady_clock::now();
  client.stop();
  const auto took = std::chrono::steady_clock::now() - start;
  EXPECT_LT(took, std::chrono::milliseconds(500));
  EXPECT_FALSE(client.connected());
}

TEST_F(IgtlClient, StopReturnsPromptlyWhileAFullQueueHoldsTheIoThread) {
  TestServer server;
  ASSERT_TRUE(server.ok());
  ScanQueue queue(1);
  IgtlScanClient client(options_for(server.port()), queue);
  igtl::ClientSocket::Pointer connection = server.accept();
  ASSERT_TRUE(connection.IsNotNull());
  for (int i = 0; i < 3; ++i) {
    igtl::ImageMessage::Pointer m = igtl::ImageMessage::New();
    m->SetDeviceName("Image_Reference");
    m->SetDimensions(8, 6, 1);
    m->SetScalarType(igtl::ImageMessage::TYPE_UINT8);
    m->SetSpacing(0.1f, 0.1f, 1.0f);  // the library's default spacing is 0
    m->AllocateScalars();
    std::memset(m->GetScalarPointer(), i, static_cast<std::size_t>(m->GetImageSize()));
    igtl::TimeStamp::Pointer ts = stamp(1.0 + i);
    m->SetTimeStamp(ts);
    m->Pack();
    send(*connection, *m);
  }
  // The first scan fills the queue; the second holds the IO thread in push().
  ASSERT_TRUE(eventually([&] { return client.counters().accepted.load() == 2u; }))
      << client.last_error();
  const auto start = std::chrono::steady_clock::now();
  client.stop();
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::milliseconds(500));
  EXPECT_EQ(client.counters().accepted.load(), 1u);  // the held scan was not handed over
  EXPECT_EQ(queue.take_all().size(), 1u);
}

}  // namespace
}  // namespace echoslice::io
