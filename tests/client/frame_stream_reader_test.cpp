// echoslice::client::FrameStreamReader against the daemon's FrameStreamServer in process
// (frames of known pixels published by the test) and against scripted servers sending what
// the daemon never would: cut messages, lengths over the limits, silences (the deadline).

#include "echoslice/client/frame_stream_reader.hpp"

#include <chrono>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <boost/asio.hpp>

#include "echoslice/daemon/serve/frame_stream_server.hpp"
#include "reference/pattern_frame.hpp"
#include "scripted_server.hpp"

namespace echoslice::client {
namespace {

using echoslice::testing::FrameFields;
using echoslice::testing::ScriptedServer;
using ::testing::HasSubstr;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

constexpr std::uint32_t kWidth = 40;
constexpr std::uint32_t kHeight = 24;

daemon::FrameStreamConfig loopback_any_port(std::uint32_t max_clients = 16) {
  daemon::FrameStreamConfig config;
  config.enabled = true;
  config.port = 0;
  config.max_clients = max_clients;
  return config;
}

FrameStreamOptions with_deadline(std::chrono::milliseconds deadline) {
  FrameStreamOptions options;
  options.deadline = deadline;
  return options;
}

std::shared_ptr<const daemon::Frame> pattern_frame(std::uint64_t number) {
  return testing::pattern_frame(number, {kWidth, kHeight, true, 10.25});
}

FrameStreamReader connected(std::uint16_t port, FrameStreamOptions options = {}) {
  auto reader = FrameStreamReader::connect("127.0.0.1", port, options);
  EXPECT_TRUE(reader) << reader.error().message;
  return std::move(reader).value();
}

// A scripted server that sends `bytes` and then closes (or holds the connection, silent).
std::unique_ptr<ScriptedServer> sending(std::string bytes, bool then_hold = false) {
  return std::make_unique<ScriptedServer>(
      [bytes, then_hold](ScriptedServer& server, ScriptedServer::Socket& socket) {
        ScriptedServer::send(socket, bytes);
        if (then_hold) server.hold();
      });
}

std::string a_hello() { return testing::hello_message(1, "scripted frame stream"); }

TEST(ClientFrameStream, ReadsTheHelloAndFramesOfTheRealServerInBothFormats) {
  daemon::LatestFrame frames;
  daemon::FrameStreamServer server(loopback_any_port(), frames);
  FrameStreamReader reader = connected(server.port());
  EXPECT_EQ(reader.hello().format, PixelFormat::Jpeg);  // output.frame_stream_format's default
  EXPECT_THAT(reader.hello().text, HasSubstr("echosliced"));

  frames.publish(pattern_frame(1));
  auto jpeg = reader.next_frame();
  ASSERT_TRUE(jpeg) << jpeg.error().message;
  EXPECT_EQ(jpeg->header.number, 1u);
  EXPECT_EQ(jpeg->header.width, kWidth);
  EXPECT_EQ(jpeg->header.height, kHeight);
  EXPECT_EQ(jpeg->header.format, PixelFormat::Jpeg);
  EXPECT_EQ(jpeg->header.scans, 3u);
  EXPECT_EQ(jpeg->header.oldest_scan_time_s, 10.25);  // f64 on the wire: exact
  EXPECT_EQ(jpeg->header.newest_scan_time_s, 11.25);
  ASSERT_EQ(jpeg->payload.size(), jpeg->header.payload_bytes);
  ASSERT_GE(jpeg->payload.size(), 4u);
  EXPECT_EQ(jpeg->payload[0], 0xff);  // a JPEG file: SOI, then a marker
  EXPECT_EQ(jpeg->payload[1], 0xd8);

  ASSERT_TRUE(reader.choose_format(PixelFormat::Rgba8));
  // A frame already on its way may still come as JPEG; the header says which.
  std::vector<std::uint8_t> payload;
  for (std::uint64_t number = 2; number < 10; ++number) {
    frames.publish(pattern_frame(number));
    auto header = reader.next_frame(payload);
    ASSERT_TRUE(header) << header.error().message;
    if (header->format != PixelFormat::Rgba8) continue;
    EXPECT_EQ(header->number, number);
    EXPECT_EQ(payload, pattern_frame(number)->image.pixels);  // RGBA8: bit-exact
    EXPECT_GT(reader.bytes_read(), payload.size());
    return;
  }
  FAIL() << "no RGBA8 frame after the command";
}

TEST(ClientFrameStream, SendsTheDocumentedFormatCommand) {
  std::string command;
  ScriptedServer server([&command](ScriptedServer& s, ScriptedServer::Socket& socket) {
    ScriptedServer::send(socket, a_hello());
    command.resize(8);
    boost::system::error_code ec;
    boost::asio::read(socket, boost::asio::buffer(command), ec);
    s.hold();
  });
  FrameStreamReader reader = connected(server.port());
  ASSERT_TRUE(reader.choose_format(PixelFormat::Rgba8));
  std::this_thread::sleep_for(100ms);
  server.release();
  // "ESLC", u16 version 1, u8 pixel format (2 RGBA8), one zero byte.
  EXPECT_EQ(command, std::string("ESLC\x01\x00\x02\x00", 8));
}

TEST(ClientFrameStream, AClientOverTheLimitGetsTheServersReasonAsAnErrorValue) {
  daemon::LatestFrame frames;
  daemon::FrameStreamServer server(loopback_any_port(1), frames);
  FrameStreamReader first = connected(server.port());
  auto second = FrameStreamReader::connect("127.0.0.1", server.port());
  ASSERT_FALSE(second);
  EXPECT_EQ(second.error().code, Errc::server_error);
  EXPECT_THAT(second.error().message, HasSubstr("too many clients"));
  EXPECT_THAT(second.error().message, HasSubstr("frame_stream_max_clients"));
}

TEST(ClientFrameStream, TheServerStoppingEndsTheStreamAsAValue) {
  daemon::LatestFrame frames;
  auto server = std::make_unique<daemon::FrameStreamServer>(loopback_any_port(), frames);
  FrameStreamReader reader = connected(server->port());
  server.reset();
  auto frame = reader.next_frame();
  ASSERT_FALSE(frame);
  EXPECT_TRUE(connection_ended(frame.error().code)) << frame.error().message;
  EXPECT_FALSE(reader.is_open());
  auto again = reader.next_frame();
  ASSERT_FALSE(again);
  EXPECT_EQ(again.error().code, boost::asio::error::not_connected);
}

TEST(ClientFrameStream, NothingListeningIsAnErrorValueNotAnException) {
  std::uint16_t port = 0;
  {
    boost::asio::io_context context;
    boost::asio::ip::tcp::acceptor taken(context, {boost::asio::ip::make_address("127.0.0.1"), 0});
    port = taken.local_endpoint().port();
  }  // closed: nothing listens there now
  auto reader = FrameStreamReader::connect("127.0.0.1", port);
  ASSERT_FALSE(reader);
  EXPECT_EQ(reader.error().code, boost::asio::error::connection_refused);
  EXPECT_THAT(reader.error().message, HasSubstr("cannot connect"));
}

TEST(ClientFrameStream, WaitingPastTheDeadlineForAFrameLeavesTheConnectionUsable) {
  daemon::LatestFrame frames;
  daemon::FrameStreamServer server(loopback_any_port(), frames);
  FrameStreamReader reader = connected(server.port(), with_deadline(200ms));
  const auto start = Clock::now();
  auto none = reader.next_frame();
  const auto waited = Clock::now() - start;
  ASSERT_FALSE(none);
  EXPECT_EQ(none.error().code, boost::asio::error::timed_out);
  EXPECT_GE(waited, 200ms);
  EXPECT_LT(waited, 2s);
  EXPECT_TRUE(reader.is_open());
  frames.publish(pattern_frame(1));
  auto frame = reader.next_frame();
  ASSERT_TRUE(frame) << frame.error().message;
  EXPECT_EQ(frame->header.number, 1u);
}

TEST(ClientFrameStream, AServerThatStallsInsideAFrameIsLeftAtTheDeadline) {
  const std::string header = testing::frame_header_message({}, 32);
  auto server = sending(a_hello() + header.substr(0, 20), true);
  FrameStreamReader reader = connected(server->port(), with_deadline(300ms));
  const auto start = Clock::now();
  auto frame = reader.next_frame();
  const auto waited = Clock::now() - start;
  ASSERT_FALSE(frame);
  EXPECT_EQ(frame.error().code, boost::asio::error::timed_out);
  EXPECT_GE(waited, 300ms);
  EXPECT_LT(waited, 3s);
  EXPECT_FALSE(reader.is_open());  // cut inside a message: the stream cannot be resumed
}

TEST(ClientFrameStream, AServerSilentAfterConnectingFailsConnectAtTheDeadline) {
  ScriptedServer server([](ScriptedServer& s, ScriptedServer::Socket&) { s.hold(); });
  const auto start = Clock::now();
  auto reader = FrameStreamReader::connect("127.0.0.1", server.port(), with_deadline(300ms));
  ASSERT_FALSE(reader);
  EXPECT_EQ(reader.error().code, boost::asio::error::timed_out);
  EXPECT_LT(Clock::now() - start, 3s);
}

TEST(ClientFrameStream, AHelloCutShortIsTruncated) {
  auto server = sending(a_hello().substr(0, 11));
  auto reader = FrameStreamReader::connect("127.0.0.1", server->port());
  ASSERT_FALSE(reader);
  EXPECT_EQ(reader.error().code, Errc::truncated);
  EXPECT_THAT(reader.error().message, HasSubstr("stream byte 0"));
}

TEST(ClientFrameStream, AFrameCutShortIsTruncatedNamingWhereItBegan) {
  const std::string frame = testing::frame_header_message({}, 32) + std::string(10, 'x');
  auto server = sending(a_hello() + frame);
  FrameStreamReader reader = connected(server->port());
  auto read = reader.next_frame();
  ASSERT_FALSE(read);
  EXPECT_EQ(read.error().code, Errc::truncated);
  EXPECT_TRUE(connection_ended(read.error().code));
  EXPECT_THAT(read.error().message, HasSubstr("frame 1's payload"));
  EXPECT_THAT(read.error().message, HasSubstr("stream byte " + std::to_string(a_hello().size())));
}

TEST(ClientFrameStream, AnOversizedHeaderLengthIsRefusedWithoutReadingIt) {
  FrameFields fields;
  fields.header_bytes = 60000;
  // Held open: a reader that trusted the length would wait for 60000 bytes until the deadline.
  auto server = sending(a_hello() + testing::frame_header_message(fields, 32), true);
  FrameStreamReader reader = connected(server->port(), with_deadline(5s));
  const auto start = Clock::now();
  auto read = reader.next_frame();
  ASSERT_FALSE(read);
  EXPECT_LT(Clock::now() - start, 2s);
  EXPECT_EQ(read.error().code, Errc::bad_header_length);
  EXPECT_THAT(read.error().message, HasSubstr("ESLF header length 60000 (version 1's is 56)"));
  EXPECT_FALSE(reader.is_open());
}

TEST(ClientFrameStream, AHelloWithAnotherHeaderLengthIsRefused) {
  auto server = sending(testing::hello_message(1, "x", 20) + std::string(8, '\0'), true);
  auto reader = FrameStreamReader::connect("127.0.0.1", server->port());
  ASSERT_FALSE(reader);
  EXPECT_EQ(reader.error().code, Errc::bad_header_length);
}

TEST(ClientFrameStream, TextOverTheDocumentsLimitIsOversized) {
  auto server = sending(testing::hello_message(1, std::string(4097, 'a')), true);
  auto reader = FrameStreamReader::connect("127.0.0.1", server->port());
  ASSERT_FALSE(reader);
  EXPECT_EQ(reader.error().code, Errc::oversized);
  EXPECT_THAT(reader.error().message, HasSubstr("4097 bytes (at most 4096)"));
}

TEST(ClientFrameStream, APayloadOverTheReadersLimitIsRefusedBeforeAnyIsRead) {
  FrameFields fields;
  fields.format = 1;  // JPEG: any length is possible
  auto server = sending(a_hello() + testing::frame_header_message(fields, 1ull << 40), true);
  FrameStreamOptions options;
  options.max_payload_bytes = 1 << 20;
  FrameStreamReader reader = connected(server->port(), options);
  auto read = reader.next_frame();
  ASSERT_FALSE(read);
  EXPECT_EQ(read.error().code, Errc::oversized);
  EXPECT_THAT(read.error().message, HasSubstr("1099511627776 bytes"));
}

TEST(ClientFrameStream, AnRgbaPayloadOfTheWrongSizeIsMalformed) {
  auto server = sending(a_hello() + testing::frame_header_message({}, 31) + std::string(31, 'x'));
  FrameStreamReader reader = connected(server->port());
  auto read = reader.next_frame();
  ASSERT_FALSE(read);
  EXPECT_EQ(read.error().code, Errc::malformed);
  EXPECT_THAT(read.error().message, HasSubstr("width·height·4 = 32"));
}

TEST(ClientFrameStream, BadMagicVersionAndFormatAreEachNamed) {
  struct Case {
    std::string bytes;
    Errc code;
    const char* says;
  };
  FrameFields version_2;
  version_2.version = 2;
  FrameFields format_7;
  format_7.format = 7;
  const std::vector<Case> cases = {
      {"GET / HTTP/1.1\r\n", Errc::bad_magic, "47 45 54 20"},
      {testing::frame_header_message(version_2, 32), Errc::bad_version, "ESLF version 2"},
      {testing::frame_header_message(format_7, 32), Errc::unknown_format, "pixel format 7"},
  };
  for (const Case& c : cases) {
    auto server = sending(a_hello() + c.bytes, true);
    FrameStreamReader reader = connected(server->port());
    auto read = reader.next_frame();
    ASSERT_FALSE(read) << c.says;
    EXPECT_EQ(read.error().code, c.code) << read.error().message;
    EXPECT_THAT(read.error().message, HasSubstr(c.says));
    EXPECT_FALSE(reader.is_open());
  }
}

TEST(ClientFrameStream, AnErrorMessageAfterTheHelloCarriesTheServersText) {
  auto server = sending(a_hello() + testing::error_message("pixel format 7 (known: 1 JPEG, 2 "
                                                           "RGBA8); closing"));
  FrameStreamReader reader = connected(server->port());
  auto read = reader.next_frame();
  ASSERT_FALSE(read);
  EXPECT_EQ(read.error().code, Errc::server_error);
  EXPECT_THAT(read.error().message, HasSubstr("the server says: pixel format 7"));
}

TEST(ClientFrameStream, ReadsAScriptedFrameFieldByField) {
  FrameFields fields;
  fields.number = 0x0102030405060708ull;
  fields.scans = 77;
  const std::string pixels(32, '\x7f');
  auto server = sending(a_hello() + testing::frame_header_message(fields, 32) + pixels);
  FrameStreamReader reader = connected(server->port());
  EXPECT_EQ(reader.hello().text, "scripted frame stream");
  auto frame = reader.next_frame();
  ASSERT_TRUE(frame) << frame.error().message;
  EXPECT_EQ(frame->header.number, 0x0102030405060708ull);
  EXPECT_EQ(frame->header.width, 4u);
  EXPECT_EQ(frame->header.height, 2u);
  EXPECT_EQ(frame->header.format, PixelFormat::Rgba8);
  EXPECT_EQ(frame->header.scans, 77u);
  EXPECT_EQ(frame->header.oldest_scan_time_s, 1.5);
  EXPECT_EQ(frame->header.newest_scan_time_s, 2.25);
  EXPECT_EQ(std::string(frame->payload.begin(), frame->payload.end()), pixels);
  auto end = reader.next_frame();
  ASSERT_FALSE(end);
  EXPECT_EQ(end.error().code, boost::asio::error::eof);
}

}  // namespace
}  // namespace echoslice::client
