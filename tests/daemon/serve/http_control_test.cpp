// The control side of HttpServer in process, without a renderer: POST /control and the
// WebSocket /ws against a real Controls, with real clients on loopback; the token, the
// loopback rule, the request limits; frames over /ws decoded by OpenImageIO.

#include <chrono>
#include <fstream>
#include <thread>

#include <OpenImageIO/imagebuf.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "clients/http_client.hpp"
#include "clients/websocket_client.hpp"
#include "echoslice/daemon/serve/http_server.hpp"
#include "fixtures/temp_dir.hpp"

namespace echoslice::daemon {
namespace {

using echoslice::testing::HttpClient;
using echoslice::testing::TempDir;
using echoslice::testing::WebSocketClient;
using echoslice::testing::WebSocketMessage;
using nlohmann::json;
using ::testing::HasSubstr;
using namespace std::chrono_literals;

constexpr std::string_view kToken = "0123456789abcdef-token";

DaemonStatus no_sources() { return {}; }

// A grey frame of one level, numbered.
std::shared_ptr<const Frame> grey_frame(std::uint64_t number, std::uint8_t level) {
  auto frame = std::make_shared<Frame>();
  frame->number = number;
  frame->image.width = 32;
  frame->image.height = 16;
  frame->image.pixels.assign(std::size_t{4} * 32 * 16, level);
  for (std::size_t i = 3; i < frame->image.pixels.size(); i += 4) frame->image.pixels[i] = 255;
  frame->oldest_scan_time_s = 1.0;
  frame->newest_scan_time_s = 1.0 + static_cast<double>(number);
  return frame;
}

// A server whose commands go to a real Controls (the daemon's wiring, without GL).
struct ControlledServer {
  explicit ControlledServer(HttpConfig config)
      : server(
            config, frames, no_sources,
            [this](std::string_view command) { return controls.apply(command, std::nullopt); },
            [this](unsigned status, const std::string& why) {
              return controls.refuse(status, why);
            }) {}
  LatestFrame frames;
  Controls controls{RenderOptions{}};
  HttpServer server;
};

HttpConfig loopback(std::string token = {}, std::uint32_t max_requests_per_s = 50) {
  HttpConfig config;
  config.port = 0;
  config.control_token = std::move(token);
  config.max_requests_per_s = max_requests_per_s;
  return config;
}

TEST(HttpControl, PostAppliesACommandAndAnswersBadOnesWith4xxOnTheSameConnection) {
  ControlledServer s(loopback());
  HttpClient client(s.server.port());
  const auto applied = client.post("/control", R"({"set": {"light.tilt": 35}})");
  ASSERT_EQ(applied.status, 200u) << applied.body << applied.error;
  EXPECT_EQ(json::parse(applied.body)["version"], 1);
  EXPECT_EQ(s.controls.newer_than(0)->settings.light.tilt_deg, 35.0);

  const auto malformed = client.post("/control", R"({"set": {"light.tilt": )");
  EXPECT_EQ(malformed.status, 400u);
  EXPECT_THAT(json::parse(malformed.body)["error"].get<std::string>(), HasSubstr("not JSON"));
  const auto invalid = client.post("/control", R"({"set": {"light.tilt": 95}})");
  EXPECT_EQ(invalid.status, 400u);
  EXPECT_THAT(invalid.body, HasSubstr("light.tilt"));
  EXPECT_EQ(s.controls.version(), 1u);

  const auto get = client.get("/control");
  EXPECT_EQ(get.status, 405u);
  EXPECT_EQ(get.headers.at("allow"), "POST");
  EXPECT_EQ(client.get("/health").status, 200u);  // the connection carries on

  HttpClient big(s.server.port());
  const auto oversized = big.post("/control", std::string(20 * 1024, ' '));
  EXPECT_EQ(oversized.status, 413u) << oversized.error;
  EXPECT_THAT(oversized.body, HasSubstr("over 16384 bytes"));
  EXPECT_EQ(HttpClient(s.server.port()).get("/health").status, 200u);
  EXPECT_EQ(s.controls.refused(), 2u);  // the malformed and the invalid command
}

TEST(HttpControl, WithATokenConfiguredCommandsNeedIt) {
  ControlledServer s(loopback(std::string(kToken)));
  HttpClient client(s.server.port());
  const std::string command = R"({"set": {"render.skip": 2}})";
  const auto missing = client.post("/control", command);
  EXPECT_EQ(missing.status, 401u);
  EXPECT_THAT(missing.body, HasSubstr("control needs the token"));
  EXPECT_EQ(client.post("/control", command, "Authorization: Bearer wrong-token-0123456789").status,
            401u);
  EXPECT_EQ(s.controls.version(), 0u);
  EXPECT_EQ(client.post("/control", command, "Authorization: Bearer " + std::string(kToken)).status,
            200u);
  EXPECT_EQ(client.post("/control?token=" + std::string(kToken), command).status, 200u);
  EXPECT_EQ(s.controls.version(), 2u);
  EXPECT_EQ(s.controls.refused(), 2u);
}

TEST(HttpControl, BeyondLoopbackWithoutATokenControlIsRefusedButFramesAreServed) {
  HttpConfig everywhere = loopback();
  everywhere.address = "0.0.0.0";
  ControlledServer s(everywhere);
  s.frames.publish(grey_frame(1, 100));
  HttpClient client(s.server.port());
  const auto refused = client.post("/control", R"({"set": {"render.skip": 2}})");
  EXPECT_EQ(refused.status, 403u);
  EXPECT_THAT(refused.body, HasSubstr("http.control_token is not set"));
  EXPECT_EQ(s.controls.version(), 0u);
  EXPECT_EQ(client.get("/frame.jpg").status, 200u);
}

TEST(HttpControl, RequestsOverTheRateAreAnswered429UntilTheRateAllowsAgain) {
  ControlledServer s(loopback({}, 2));
  HttpClient client(s.server.port());
  // A burst of two is allowed; of eight back to back at least one is over, however slowly
  // this machine runs them (it would have to take 3 s for all to pass).
  unsigned limited = 0;
  std::string retry_after;
  for (int i = 0; i < 8; ++i) {
    const auto reply = client.get("/health");
    if (reply.status == 429u) {
      ++limited;
      retry_after = reply.headers.count("retry-after") ? reply.headers.at("retry-after") : "";
    } else {
      EXPECT_EQ(reply.status, 200u) << reply.error;
    }
  }
  EXPECT_GE(limited, 1u);
  EXPECT_EQ(retry_after, "1");
  EXPECT_EQ(s.server.status().rate_limited, limited);
  std::this_thread::sleep_for(1100ms);
  EXPECT_EQ(client.get("/health").status, 200u);
}

// The next message of `type` ("frame", "reply"); a frame's header is followed by its image.
json next_of(WebSocketClient& ws, std::string_view type, std::string* image = nullptr) {
  for (int i = 0; i < 20; ++i) {
    const WebSocketMessage message = ws.read();
    if (!message.error.empty()) {
      ADD_FAILURE() << "websocket: " << message.error;
      return {};
    }
    if (!message.text) {
      ADD_FAILURE() << "a binary message without its header";
      continue;
    }
    const json header = json::parse(message.data);
    std::string bytes;
    if (header["type"] == "frame") {
      const WebSocketMessage jpeg = ws.read();
      EXPECT_FALSE(jpeg.text);
      EXPECT_EQ(jpeg.data.size(), header["bytes"].get<std::size_t>());
      bytes = jpeg.data;
    }
    if (header["type"] == type) {
      if (image) *image = bytes;
      return header;
    }
  }
  ADD_FAILURE() << "no " << type << " message in 20";
  return {};
}

TEST(HttpControl, WebSocketCarriesFramesAsHeaderAndJpegAndAnswersCommands) {
  ControlledServer s(loopback());
  s.frames.publish(grey_frame(1, 100));
  WebSocketClient ws(s.server.port(), "/ws");
  ASSERT_FALSE(ws.error()) << ws.error().message();
  std::string jpeg;
  json header = next_of(ws, "frame", &jpeg);
  EXPECT_EQ(header["number"], 1);
  EXPECT_EQ(header["width"], 32);
  EXPECT_EQ(header["scan_time_range"][1], 2.0);
  // The image decodes to the published grey (JPEG of a flat field: within 2 levels).
  TempDir dir;
  const auto file = dir / "frame.jpg";
  std::ofstream(file, std::ios::binary) << jpeg;
  OIIO::ImageBuf image(file.string());
  ASSERT_TRUE(image.read(0, 0, true, OIIO::TypeDesc::UINT8)) << image.geterror();
  EXPECT_EQ(image.spec().width, 32);
  float pixel[3];
  image.getpixel(10, 8, pixel, 3);
  EXPECT_NEAR(pixel[0] * 255.0f, 100.0f, 2.0f);

  ASSERT_FALSE(ws.send_text(R"({"set": {"light.aperture": 20}})"));
  const json reply = next_of(ws, "reply");
  EXPECT_EQ(reply["ok"], true) << reply.dump();
  EXPECT_EQ(reply["version"], 1);
  EXPECT_EQ(s.controls.newer_than(0)->settings.light.aperture_deg, 20.0);
  ASSERT_FALSE(ws.send_text(R"({"set": {"light.aperture": 50}})"));
  const json refused = next_of(ws, "reply");
  EXPECT_EQ(refused["ok"], false);
  EXPECT_EQ(refused["status"], 400);
  EXPECT_THAT(refused["error"].get<std::string>(), HasSubstr("light.aperture"));

  s.frames.publish(grey_frame(2, 160));
  EXPECT_EQ(next_of(ws, "frame")["number"], 2);
  EXPECT_EQ(s.server.status().websocket_clients, 1u);
}

TEST(HttpControl, WebSocketCommandsNeedTheTokenWhenOneIsConfigured) {
  ControlledServer s(loopback(std::string(kToken)));
  s.frames.publish(grey_frame(1, 100));
  WebSocketClient anonymous(s.server.port(), "/ws");
  ASSERT_FALSE(anonymous.error()) << anonymous.error().message();
  EXPECT_EQ(next_of(anonymous, "frame")["number"], 1);  // frames need no token
  ASSERT_FALSE(anonymous.send_text(R"({"set": {"render.skip": 2}})"));
  const json refused = next_of(anonymous, "reply");
  EXPECT_EQ(refused["status"], 401);
  EXPECT_EQ(s.controls.version(), 0u);

  WebSocketClient trusted(s.server.port(), "/ws?token=" + std::string(kToken));
  ASSERT_FALSE(trusted.error()) << trusted.error().message();
  ASSERT_FALSE(trusted.send_text(R"({"set": {"render.skip": 2}})"));
  EXPECT_EQ(next_of(trusted, "reply")["ok"], true);
  EXPECT_EQ(s.controls.version(), 1u);
}

TEST(HttpControl, AServerWithoutControlAnswers404ForCommands) {
  LatestFrame frames;
  HttpServer server(loopback(), frames, no_sources);
  HttpClient client(server.port());
  EXPECT_EQ(client.post("/control", R"({"set": {"render.skip": 2}})").status, 404u);
}

}  // namespace
}  // namespace echoslice::daemon
