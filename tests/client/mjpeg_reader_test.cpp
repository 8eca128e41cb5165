// echoslice::client::MjpegReader against the daemon's HttpServer in process (frames published
// by the test) and against scripted servers answering GET /stream.mjpg with what the daemon
// never would: other statuses and types, parts without or with wrong lengths, silences.

#include "echoslice/client/mjpeg_reader.hpp"

#include <chrono>
#include <memory>
#include <string>
#include <thread>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <boost/asio.hpp>

#include "echoslice/daemon/serve/http_server.hpp"
#include "reference/pattern_frame.hpp"
#include "scripted_server.hpp"

namespace echoslice::client {
namespace {

using echoslice::testing::ScriptedServer;
using ::testing::HasSubstr;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

constexpr std::uint32_t kWidth = 40;
constexpr std::uint32_t kHeight = 24;

daemon::HttpConfig loopback_any_port(std::uint32_t max_clients = 64) {
  daemon::HttpConfig config;
  config.port = 0;
  config.max_clients = max_clients;
  return config;
}

daemon::DaemonStatus no_status() { return {}; }

MjpegOptions with_deadline(std::chrono::milliseconds deadline) {
  MjpegOptions options;
  options.deadline = deadline;
  return options;
}

MjpegReader connected(std::uint16_t port, MjpegOptions options = {}) {
  auto reader = MjpegReader::connect("127.0.0.1", port, options);
  EXPECT_TRUE(reader) << reader.error().message;
  return std::move(reader).value();
}

// The response head docs/protocol.md gives, then `rest`; the server reads the request first.
std::unique_ptr<ScriptedServer> answering(std::string rest, bool then_hold = false,
                                          std::string head =
                                              "HTTP/1.1 200 OK\r\nContent-Type: "
                                              "multipart/x-mixed-replace; "
                                              "boundary=echosliceframe\r\n\r\n") {
  return std::make_unique<ScriptedServer>(
      [head, rest, then_hold](ScriptedServer& server, ScriptedServer::Socket& socket) {
        boost::asio::streambuf request;
        boost::system::error_code ec;
        boost::asio::read_until(socket, request, "\r\n\r\n", ec);
        ScriptedServer::send(socket, head + rest);
        if (then_hold) server.hold();
      });
}

// One part as the document shows it.
std::string part(std::string_view jpeg, std::uint64_t number = 42) {
  return "--echosliceframe\r\nContent-Type: image/jpeg\r\nContent-Length: " +
         std::to_string(jpeg.size()) + "\r\nX-Frame-Number: " + std::to_string(number) +
         "\r\nX-Scan-Time-Range: 1700000000.000000 1700000003.400000\r\n\r\n" + std::string(jpeg) +
         "\r\n";
}

TEST(ClientMjpeg, ReadsThePartsOfTheRealServer) {
  daemon::LatestFrame frames;
  daemon::HttpServer server(loopback_any_port(), frames, no_status);
  MjpegReader reader = connected(server.port());
  EXPECT_EQ(reader.boundary(), "echosliceframe");
  for (std::uint64_t number = 1; number <= 3; ++number) {
    frames.publish(testing::pattern_frame(number, {kWidth, kHeight}));
    auto part = reader.next_part();
    ASSERT_TRUE(part) << part.error().message;
    EXPECT_EQ(part->content_type, "image/jpeg");
    ASSERT_TRUE(part->number);
    EXPECT_EQ(*part->number, number);
    ASSERT_TRUE(part->oldest_scan_time_s && part->newest_scan_time_s);
    EXPECT_DOUBLE_EQ(*part->oldest_scan_time_s, 10.0);  // pattern_frame's, 6 decimals
    EXPECT_DOUBLE_EQ(*part->newest_scan_time_s, 10.0 + static_cast<double>(number));
    ASSERT_EQ(part->jpeg.size(), part->content_length);
    ASSERT_GE(part->jpeg.size(), 2u);
    EXPECT_EQ(part->jpeg[0], 0xff);  // SOI
    EXPECT_EQ(part->jpeg[1], 0xd8);
    EXPECT_GT(part->wire_bytes, part->jpeg.size());
  }
}

TEST(ClientMjpeg, AClientOverTheLimitGetsTheStatusAsAnErrorValue) {
  daemon::LatestFrame frames;
  daemon::HttpServer server(loopback_any_port(1), frames, no_status);
  MjpegReader first = connected(server.port());
  std::this_thread::sleep_for(100ms);  // the server has counted the first
  auto second = MjpegReader::connect("127.0.0.1", server.port());
  ASSERT_FALSE(second);
  EXPECT_THAT(second.error().message, HasSubstr("503"));
  EXPECT_EQ(second.error().code, Errc::bad_response);
}

TEST(ClientMjpeg, TheServerStoppingEndsTheStreamAsAValue) {
  daemon::LatestFrame frames;
  auto server = std::make_unique<daemon::HttpServer>(loopback_any_port(), frames, no_status);
  MjpegReader reader = connected(server->port());
  frames.publish(testing::pattern_frame(1, {kWidth, kHeight}));
  ASSERT_TRUE(reader.next_part());
  server.reset();
  auto part = reader.next_part();
  ASSERT_FALSE(part);
  EXPECT_TRUE(connection_ended(part.error().code)) << part.error().message;
}

TEST(ClientMjpeg, WaitingPastTheDeadlineForAPartLeavesTheConnectionUsable) {
  daemon::LatestFrame frames;
  daemon::HttpServer server(loopback_any_port(), frames, no_status);
  MjpegReader reader = connected(server.port(), with_deadline(200ms));
  const auto start = Clock::now();
  auto none = reader.next_part();
  ASSERT_FALSE(none);
  EXPECT_EQ(none.error().code, boost::asio::error::timed_out);
  EXPECT_GE(Clock::now() - start, 200ms);
  EXPECT_TRUE(reader.is_open());
  frames.publish(testing::pattern_frame(1, {kWidth, kHeight}));
  auto part = reader.next_part();
  ASSERT_TRUE(part) << part.error().message;
  EXPECT_EQ(part->number, 1u);
}

TEST(ClientMjpeg, ReadsScriptedPartsFieldByFieldWhateverTheHeaderCase) {
  const std::string odd_case =
      "--echosliceframe\r\ncontent-type: image/jpeg\r\nCONTENT-LENGTH: 3\r\n"
      "x-settings-version: 9\r\nX-Unknown: kept out\r\n\r\nabc\r\n";
  auto server = answering(part("JPEG bytes") + odd_case);
  MjpegReader reader = connected(server->port());
  auto first = reader.next_part();
  ASSERT_TRUE(first) << first.error().message;
  EXPECT_EQ(std::string(first->jpeg.begin(), first->jpeg.end()), "JPEG bytes");
  EXPECT_EQ(first->number, 42u);
  EXPECT_EQ(first->oldest_scan_time_s, 1700000000.0);
  EXPECT_EQ(first->newest_scan_time_s, 1700000003.4);
  EXPECT_FALSE(first->settings_version);
  EXPECT_EQ(first->wire_bytes, part("JPEG bytes").size());
  auto second = reader.next_part();
  ASSERT_TRUE(second) << second.error().message;
  EXPECT_EQ(std::string(second->jpeg.begin(), second->jpeg.end()), "abc");
  EXPECT_EQ(second->settings_version, 9u);
  EXPECT_FALSE(second->number);
  auto end = reader.next_part();
  ASSERT_FALSE(end);
  EXPECT_EQ(end.error().code, boost::asio::error::eof);
}

TEST(ClientMjpeg, AnotherStatusOrTypeIsABadResponse) {
  {
    auto server = answering("no such path", false,
                            "HTTP/1.1 404 Not Found\r\nContent-Type: text/plain\r\n\r\n");
    auto reader = MjpegReader::connect("127.0.0.1", server->port());
    ASSERT_FALSE(reader);
    EXPECT_EQ(reader.error().code, Errc::bad_response);
    EXPECT_THAT(reader.error().message, HasSubstr("404 Not Found"));
  }
  {
    auto server = answering("", false, "HTTP/1.1 200 OK\r\nContent-Type: image/jpeg\r\n\r\n");
    auto reader = MjpegReader::connect("127.0.0.1", server->port());
    ASSERT_FALSE(reader);
    EXPECT_EQ(reader.error().code, Errc::bad_response);
    EXPECT_THAT(reader.error().message, HasSubstr("multipart/x-mixed-replace"));
  }
  {
    auto server = answering("", false, "SSH-2.0-OpenSSH_9.2\r\n\r\n");
    auto reader = MjpegReader::connect("127.0.0.1", server->port());
    ASSERT_FALSE(reader);
    EXPECT_THAT(reader.error().message, HasSubstr("not an HTTP response"));
  }
}

TEST(ClientMjpeg, APartWithoutContentLengthIsMalformed) {
  auto server = answering("--echosliceframe\r\nContent-Type: image/jpeg\r\n\r\nabc\r\n", true);
  MjpegReader reader = connected(server->port());
  auto read = reader.next_part();
  ASSERT_FALSE(read);
  EXPECT_EQ(read.error().code, Errc::malformed);
  EXPECT_THAT(read.error().message, HasSubstr("without Content-Length"));
  EXPECT_FALSE(reader.is_open());
}

TEST(ClientMjpeg, ALengthOverTheLimitIsRefusedBeforeAnyIsRead) {
  auto server = answering("--echosliceframe\r\nContent-Length: 99999999999\r\n\r\n", true);
  MjpegOptions options;
  options.max_part_bytes = 1 << 20;
  MjpegReader reader = connected(server->port(), options);
  const auto start = Clock::now();
  auto read = reader.next_part();
  ASSERT_FALSE(read);
  EXPECT_LT(Clock::now() - start, 2s);
  EXPECT_EQ(read.error().code, Errc::oversized);
  EXPECT_THAT(read.error().message, HasSubstr("Content-Length 99999999999"));
}

TEST(ClientMjpeg, HeaderLinesWithoutEndAreOversized) {
  std::string lines = "--echosliceframe\r\n";
  while (lines.size() < 20000) lines += "X-Padding: 0123456789abcdef\r\n";
  auto server = answering(lines, true);
  MjpegReader reader = connected(server->port());
  auto read = reader.next_part();
  ASSERT_FALSE(read);
  EXPECT_EQ(read.error().code, Errc::oversized);
  EXPECT_THAT(read.error().message, HasSubstr("longer than 8192 bytes"));
}

TEST(ClientMjpeg, APartCutShortIsTruncated) {
  const std::string whole = part("0123456789");
  auto server = answering(whole.substr(0, whole.size() - 6));
  MjpegReader reader = connected(server->port());
  auto read = reader.next_part();
  ASSERT_FALSE(read);
  EXPECT_EQ(read.error().code, Errc::truncated);
  EXPECT_THAT(read.error().message, HasSubstr("JPEG"));
}

TEST(ClientMjpeg, AWrongContentLengthOrBoundaryIsMalformed) {
  {
    std::string wrong = part("0123456789");
    wrong.replace(wrong.find("Length: 10"), 10, "Length: 8");
    auto server = answering(wrong, true);
    MjpegReader reader = connected(server->port());
    auto read = reader.next_part();
    ASSERT_FALSE(read);
    EXPECT_EQ(read.error().code, Errc::malformed);
    EXPECT_THAT(read.error().message, HasSubstr("expected CRLF"));
  }
  {
    auto server = answering("--otherboundary\r\nContent-Length: 1\r\n\r\nx\r\n", true);
    MjpegReader reader = connected(server->port());
    auto read = reader.next_part();
    ASSERT_FALSE(read);
    EXPECT_EQ(read.error().code, Errc::malformed);
    EXPECT_THAT(read.error().message, HasSubstr("expected \"--echosliceframe\""));
  }
}

TEST(ClientMjpeg, AServerThatStallsInsideAPartIsLeftAtTheDeadline) {
  const std::string whole = part(std::string(1000, 'j'));
  auto server = answering(whole.substr(0, 200), true);
  MjpegReader reader = connected(server->port(), with_deadline(300ms));
  const auto start = Clock::now();
  auto read = reader.next_part();
  const auto waited = Clock::now() - start;
  ASSERT_FALSE(read);
  EXPECT_EQ(read.error().code, boost::asio::error::timed_out);
  EXPECT_GE(waited, 300ms);
  EXPECT_LT(waited, 3s);
  EXPECT_FALSE(reader.is_open());
}

TEST(ClientMjpeg, PartHeadsAreParsedAsTheDocumentShowsThem) {
  MjpegPart p;
  ASSERT_TRUE(parse_mjpeg_part_head(
      "--b\r\nContent-Type: image/jpeg\r\nContent-Length: 15454\r\nX-Frame-Number: 42\r\n"
      "X-Scan-Time-Range: 1700000000.000000 1700000003.400000",
      "b", p));
  EXPECT_EQ(p.content_length, 15454u);
  EXPECT_EQ(p.number, 42u);
  EXPECT_EQ(p.newest_scan_time_s, 1700000003.4);

  const auto refused = [](std::string_view head) {
    MjpegPart q;
    auto parsed = parse_mjpeg_part_head(head, "b", q);
    EXPECT_FALSE(parsed) << head;
    return parsed ? std::string() : parsed.error().message;
  };
  EXPECT_THAT(refused("--b\r\nContent-Length: 12abc"), HasSubstr("must be a byte count"));
  EXPECT_THAT(refused("--b\r\nContent-Length: -1"), HasSubstr("must be a byte count"));
  EXPECT_THAT(refused("--b\r\nContent-Length: 1\r\nX-Frame-Number: x"),
              HasSubstr("X-Frame-Number: \"x\""));
  EXPECT_THAT(refused("--b\r\nContent-Length: 1\r\nX-Scan-Time-Range: 1.0"),
              HasSubstr("OLDEST NEWEST"));
  EXPECT_THAT(refused("--b\r\nno colon here"), HasSubstr("expected NAME: VALUE"));
  EXPECT_THAT(refused("--b\r\nContent-Length: 1\r\n\x01\x02: x"), HasSubstr("\\x01"));
}

}  // namespace
}  // namespace echoslice::client
