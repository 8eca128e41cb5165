// echoslice::client's WebSocket messages: the text the daemon's HttpServer really sends on /ws
// (frames published by the test, commands answered by a handler of the test) parsed into
// typed values, and text no server should send refused with the field named.

#include "echoslice/client/websocket_messages.hpp"

#include <string>
#include <variant>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "clients/websocket_client.hpp"
#include "echoslice/daemon/serve/http_server.hpp"
#include "reference/pattern_frame.hpp"

namespace echoslice::client {
namespace {

using echoslice::testing::WebSocketClient;
using ::testing::HasSubstr;

daemon::HttpConfig loopback_any_port() {
  daemon::HttpConfig config;
  config.port = 0;
  return config;
}

// The command's reply decided by the test: "tilt" is refused, anything else accepted as 7.
daemon::ControlReply answer(std::string_view command) {
  if (command.find("tilt") != std::string_view::npos) {
    return {400, R"({"ok": false, "error": "control: light.tilt: 400 is out of range"})"};
  }
  return {200, R"({"ok": true, "version": 7})"};
}

template <class T>
const T& as(const Result<WebSocketMessage>& message) {
  EXPECT_TRUE(message) << message.error().message;
  EXPECT_TRUE(std::holds_alternative<T>(*message));
  return std::get<T>(*message);
}

TEST(ClientWebSocket, ParsesTheRealServersFrameHeadersAndReplies) {
  daemon::LatestFrame frames;
  daemon::HttpServer server(
      loopback_any_port(), frames, [] { return daemon::DaemonStatus{}; }, answer);
  WebSocketClient ws(server.port(), websocket_target(""));
  ASSERT_FALSE(ws.error()) << ws.error().message();

  auto frame = std::make_shared<daemon::Frame>(*testing::pattern_frame(3, {40, 24}));
  frame->settings_version = 5;
  frames.publish(frame);
  const auto text = ws.read();
  ASSERT_TRUE(text.error.empty()) << text.error;
  ASSERT_TRUE(text.text);
  const auto header_message = parse_websocket_message(text.data);
  const auto& header = as<WebSocketFrameHeader>(header_message);
  EXPECT_EQ(header.number, 3u);
  EXPECT_EQ(header.width, 40u);
  EXPECT_EQ(header.height, 24u);
  EXPECT_EQ(header.format, "jpeg");
  EXPECT_EQ(header.oldest_scan_time_s, 10.0);
  EXPECT_EQ(header.newest_scan_time_s, 13.0);
  EXPECT_EQ(header.settings_version, 5u);
  const auto image = ws.read();
  ASSERT_TRUE(image.error.empty()) << image.error;
  EXPECT_FALSE(image.text);
  EXPECT_EQ(image.data.size(), header.bytes);

  ASSERT_FALSE(ws.send_text(R"({"set": {"light.enabled": true}})"));
  const auto accepted_message = parse_websocket_message(ws.read().data);
  const auto& accepted = as<WebSocketReply>(accepted_message);
  EXPECT_TRUE(accepted.ok);
  EXPECT_EQ(accepted.status, 200u);
  EXPECT_EQ(accepted.version, 7u);

  ASSERT_FALSE(ws.send_text(R"({"set": {"light.tilt": 400}})"));
  const auto refused_message = parse_websocket_message(ws.read().data);
  const auto& refused = as<WebSocketReply>(refused_message);
  EXPECT_FALSE(refused.ok);
  EXPECT_EQ(refused.status, 400u);
  EXPECT_EQ(refused.error, "control: light.tilt: 400 is out of range");
}

TEST(ClientWebSocket, TheDocumentsExamplesParse) {
  const auto frame_message = parse_websocket_message(
      R"({"type": "frame", "number": 42, "width": 768, "height": 407, "format": "jpeg",
          "bytes": 15454, "scan_time_range": [1700000000.0, 1700000003.4],
          "settings_version": 7})");
  const auto& frame = as<WebSocketFrameHeader>(frame_message);
  EXPECT_EQ(frame.number, 42u);
  EXPECT_EQ(frame.bytes, 15454u);
  EXPECT_EQ(frame.newest_scan_time_s, 1700000003.4);
  const auto reply_message =
      parse_websocket_message(R"({"type": "reply", "status": 200, "ok": true, "version": 7})");
  EXPECT_EQ(as<WebSocketReply>(reply_message).version, 7u);
  const auto other_message = parse_websocket_message(R"({"type": "hint", "text": "later"})");
  EXPECT_EQ(as<OtherWebSocketMessage>(other_message).type, "hint");
}

TEST(ClientWebSocket, MessagesNoServerShouldSendAreRefusedNamingTheField) {
  const auto refused = [](std::string_view text) {
    auto message = parse_websocket_message(text);
    EXPECT_FALSE(message) << text;
    if (message) return std::string();
    EXPECT_EQ(message.error().code, Errc::malformed);
    return message.error().message;
  };
  EXPECT_THAT(refused("not json"), HasSubstr("not a JSON object"));
  EXPECT_THAT(refused("[1, 2]"), HasSubstr("not a JSON object"));
  EXPECT_THAT(refused(R"({"number": 1})"), HasSubstr("\"type\""));
  const std::string frame =
      R"({"type": "frame", "number": 1, "width": 2, "height": 3, "format": "jpeg", )"
      R"("settings_version": 0, "scan_time_range": [0, 1])";
  EXPECT_THAT(refused(frame + "}"), HasSubstr("\"bytes\""));
  EXPECT_THAT(refused(frame + R"(, "bytes": -4})"), HasSubstr("\"bytes\""));
  EXPECT_THAT(refused(R"({"type": "frame", "number": 1, "width": 5000000000, "height": 3,
                          "format": "jpeg", "bytes": 4, "settings_version": 0,
                          "scan_time_range": [0, 1]})"),
              HasSubstr("\"width\""));
  EXPECT_THAT(refused(R"({"type": "frame", "number": 1, "width": 2, "height": 3,
                          "format": "jpeg", "bytes": 4, "settings_version": 0,
                          "scan_time_range": [0]})"),
              HasSubstr("\"scan_time_range\""));
  EXPECT_THAT(refused(R"({"type": "reply", "status": 200})"), HasSubstr("\"ok\""));
  EXPECT_THAT(refused(R"({"type": "reply", "status": 400, "ok": false})"), HasSubstr("\"error\""));
}

TEST(ClientWebSocket, TheTargetCarriesTheTokenAsTheDaemonReadsIt) {
  EXPECT_EQ(websocket_target(""), "/ws");
  EXPECT_EQ(websocket_target("0123456789abcdef"), "/ws?token=0123456789abcdef");
}

}  // namespace
}  // namespace echoslice::client
