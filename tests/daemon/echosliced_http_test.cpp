// echosliced's HTTP endpoints as clients use them: the real executable in the background on
// its synthetic default (10 scans a second), real Beast clients on loopback, the frames
// decoded by OpenImageIO.

#include <signal.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <optional>
#include <regex>
#include <set>
#include <sstream>
#include <thread>
#include <utility>
#include <vector>

#include <OpenImageIO/imagebuf.h>
#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "clients/http_client.hpp"
#include "clients/websocket_client.hpp"
#include "fixtures/temp_dir.hpp"
#include "process/child_process.hpp"
#include "process/daemon_http_port.hpp"
#include "process/run_command.hpp"

namespace echoslice {
namespace {

using nlohmann::json;
using testing::ChildProcess;
using ::testing::HasSubstr;
using testing::http_port;
using testing::HttpClient;
using namespace std::chrono_literals;

constexpr int kWidth = 96;
constexpr int kHeight = 64;

std::vector<std::string> daemon_args(const testing::TempDir& dir,
                                     std::vector<std::string> more = {}) {
  std::vector<std::string> args = {ECHOSLICED_PATH,
                                   "--set",
                                   "render.width=96",
                                   "--set",
                                   "render.height=64",
                                   "--set",
                                   "render.planes=32",
                                   "--set",
                                   "daemon.status_interval_s=0.1",
                                   "--set",
                                   "output.frame_file=",
                                   "--set",
                                   "output.status_file=" + (dir / "status.json").string(),
                                   "--set",
                                   "http.listen=127.0.0.1:0"};
  args.insert(args.end(), more.begin(), more.end());
  return args;
}

// Decoded by OpenImageIO from the bytes served: width, height, and the pixels as floats.
struct Decoded {
  int width = 0;
  int height = 0;
  std::vector<float> pixels;
};

std::optional<Decoded> decode(const testing::TempDir& dir, const std::string& bytes,
                              const std::string& extension) {
  static std::atomic<int> counter{0};
  const auto file = dir / ("decoded-" + std::to_string(counter++) + extension);
  std::ofstream(file, std::ios::binary) << bytes;
  OIIO::ImageBuf image(file.string());
  if (!image.read(0, 0, true, OIIO::TypeDesc::FLOAT)) {
    ADD_FAILURE() << file << ": " << image.geterror();
    return std::nullopt;
  }
  Decoded decoded{image.spec().width, image.spec().height, {}};
  decoded.pixels.resize(
      static_cast<std::size_t>(decoded.width * decoded.height * image.spec().nchannels));
  image.get_pixels(image.roi(), OIIO::TypeDesc::FLOAT, decoded.pixels.data());
  return decoded;
}

// Prometheus text exposition: every line a comment (# HELP/# TYPE) or `name{labels} value`.
std::map<std::string, double> parse_metrics(const std::string& text) {
  const std::regex sample(
      R"(([a-zA-Z_:][a-zA-Z0-9_:]*)(\{([a-zA-Z_][a-zA-Z0-9_]*="([^"\\]|\\.)*",?)*\})? ([-+0-9.eE]+|NaN|[+-]Inf))");
  const std::regex comment(R"(# (HELP|TYPE) [a-zA-Z_:][a-zA-Z0-9_:]* .+)");
  std::map<std::string, double> samples;
  std::istringstream lines(text);
  std::string line;
  std::set<std::string> typed;
  while (std::getline(lines, line)) {
    std::smatch match;
    if (std::regex_match(line, match, comment)) {
      if (match[1] == "TYPE") {
        EXPECT_THAT(line, ::testing::MatchesRegex(".* (counter|gauge)")) << line;
        typed.insert(line.substr(7, line.rfind(' ') - 7));
      }
      continue;
    }
    EXPECT_TRUE(std::regex_match(line, match, sample)) << "not an exposition line: " << line;
    if (match.empty()) continue;
    EXPECT_TRUE(typed.count(match[1])) << "no # TYPE before " << line;
    samples[match[1].str() + match[2].str()] = std::stod(match[5]);
  }
  return samples;
}

class EchoslicedHttp : public ::testing::Test {
 protected:
  void SetUp() override {
    daemon_ = std::make_unique<ChildProcess>(daemon_args(dir_), dir_ / "log.txt");
    port_ = http_port(dir_, *daemon_);
    ASSERT_NE(port_, 0) << daemon_->output();
  }
  void TearDown() override {
    daemon_->signal(SIGTERM);
    EXPECT_EQ(daemon_->wait(30s), 0) << daemon_->output();
  }
  // The status once a frame was rendered.
  json status_with_frames(int frames) {
    const auto deadline = std::chrono::steady_clock::now() + 30s;
    json status;
    while (std::chrono::steady_clock::now() < deadline) {
      HttpClient client(port_);
      auto reply = client.get("/status");
      if (reply.status == 200) {
        status = json::parse(reply.body);
        if (status["frames"]["rendered"].get<int>() >= frames) return status;
      }
      std::this_thread::sleep_for(50ms);
    }
    ADD_FAILURE() << "fewer than " << frames << " frames in 30 s: " << status.dump(2);
    return status;
  }

  testing::TempDir dir_;
  std::unique_ptr<ChildProcess> daemon_;
  std::uint16_t port_ = 0;
};

TEST_F(EchoslicedHttp, ServesHealthStatusAndMetricsAndSaysItsUrl) {
  HttpClient client(port_);
  auto health = client.get("/health");
  EXPECT_EQ(health.status, 200u) << health.error;
  EXPECT_EQ(health.body, "ok\n");
  // Keep-alive: the same connection answers the next request.
  auto status_reply = client.get("/status");
  ASSERT_EQ(status_reply.status, 200u) << status_reply.error;
  EXPECT_EQ(status_reply.headers["content-type"], "application/json");
  const json status = json::parse(status_reply.body);
  ASSERT_EQ(status["sources"].size(), 1u) << status.dump(2);
  EXPECT_THAT(std::string(status["sources"][0]["source"]), HasSubstr("synthetic sonar"));
  EXPECT_EQ(status["http"]["url"], "http://127.0.0.1:" + std::to_string(port_) + "/");
  EXPECT_GE(status["http"]["clients"].get<int>(), 1);
  EXPECT_THAT(daemon_->output(),
              HasSubstr("serving http://127.0.0.1:" + std::to_string(port_) + "/"));

  status_with_frames(2);
  auto metrics_reply = client.get("/metrics");
  ASSERT_EQ(metrics_reply.status, 200u) << metrics_reply.error;
  EXPECT_THAT(metrics_reply.headers["content-type"], HasSubstr("text/plain; version=0.0.4"));
  const auto metrics = parse_metrics(metrics_reply.body);
  const std::string source =
      R"({index="0",source=")" + std::string(status["sources"][0]["source"]) + "\"";
  ASSERT_TRUE(metrics.count("echoslice_source_accepted_total" + source + "}"))
      << metrics_reply.body;
  EXPECT_GE(metrics.at("echoslice_source_accepted_total" + source + "}"), 1.0);
  EXPECT_TRUE(metrics.count("echoslice_source_rejected_total" + source + R"(,reason="garbage"})"));
  EXPECT_TRUE(metrics.count("echoslice_source_bytes_total" + source + "}"));
  EXPECT_GE(metrics.at("echoslice_frames_rendered_total"), 2.0);
  EXPECT_GE(metrics.at("echoslice_store_stored_total"), 2.0);
  EXPECT_TRUE(metrics.count("echoslice_store_refused_total"));
  EXPECT_EQ(metrics.at("echoslice_store_superseded_total"), 0.0);  // the renderer keeps up
  EXPECT_TRUE(metrics.count("echoslice_store_live_scans"));
  EXPECT_TRUE(metrics.count("echoslice_scans_without_own_frame_total"));
  EXPECT_GT(metrics.at("echoslice_last_render_ms"), 0.0);
  EXPECT_GE(metrics.at("echoslice_http_clients"), 1.0);
}

TEST_F(EchoslicedHttp, ServesTheLatestFrameAsPngAndJpegOfTheRenderedSize) {
  status_with_frames(20);  // 2 s of the survey: enough scans in the store to draw
  HttpClient client(port_);
  auto png = client.get("/frame.png");
  ASSERT_EQ(png.status, 200u) << png.error << png.body;
  EXPECT_EQ(png.headers["content-type"], "image/png");
  const auto png_image = decode(dir_, png.body, ".png");
  ASSERT_TRUE(png_image);
  EXPECT_EQ(png_image->width, kWidth);
  EXPECT_EQ(png_image->height, kHeight);
  auto jpeg = client.get("/frame.jpg");
  ASSERT_EQ(jpeg.status, 200u) << jpeg.error << jpeg.body;
  EXPECT_EQ(jpeg.headers["content-type"], "image/jpeg");
  EXPECT_GE(std::stoull(jpeg.headers["x-frame-number"]), 1u);
  const auto jpeg_image = decode(dir_, jpeg.body, ".jpg");
  ASSERT_TRUE(jpeg_image);
  EXPECT_EQ(jpeg_image->width, kWidth);
  EXPECT_EQ(jpeg_image->height, kHeight);
  // The survey is drawn: pixels lit above the black background.
  std::size_t lit = 0;
  for (std::size_t i = 0; i + 2 < png_image->pixels.size(); i += 4) {
    if (png_image->pixels[i] + png_image->pixels[i + 1] + png_image->pixels[i + 2] > 0.02f) ++lit;
  }
  EXPECT_GT(lit, 50u);
}

// Reads `parts` parts of /stream.mjpg; each decodes to the rendered size.
std::vector<testing::MjpegPart> read_stream(std::uint16_t port, int parts) {
  HttpClient client(port);
  EXPECT_FALSE(client.send_get("/stream.mjpg"));
  auto head = client.read_stream_head();
  EXPECT_EQ(head.status, 200u) << head.error;
  std::smatch match;
  const std::string type = head.headers["content-type"];
  EXPECT_TRUE(std::regex_match(type, match, std::regex("multipart/x-mixed-replace; boundary=(.+)")))
      << type;
  std::vector<testing::MjpegPart> read;
  for (int i = 0; i < parts && !match.empty(); ++i) {
    auto part = client.read_part(match[1].str());
    if (!part) {
      ADD_FAILURE() << "part " << i << " did not come";
      break;
    }
    EXPECT_EQ(part->headers["content-type"], "image/jpeg");
    read.push_back(std::move(*part));
  }
  return read;
}

TEST_F(EchoslicedHttp, StreamsMjpegWhosePartsAreNewFramesAsScansArrive) {
  const auto parts = read_stream(port_, 4);
  ASSERT_EQ(parts.size(), 4u);
  std::vector<Decoded> images;
  for (const auto& part : parts) {
    const auto image = decode(dir_, part.jpeg, ".jpg");
    ASSERT_TRUE(image);
    EXPECT_EQ(image->width, kWidth);
    EXPECT_EQ(image->height, kHeight);
    images.push_back(*image);
  }
  // Each part a newer frame than the one before, and the picture moves on with the scans.
  for (std::size_t i = 1; i < parts.size(); ++i) {
    EXPECT_GT(std::stoull(parts[i].headers.at("x-frame-number")),
              std::stoull(parts[i - 1].headers.at("x-frame-number")));
  }
  EXPECT_NE(images.front().pixels, images.back().pixels);
}

TEST_F(EchoslicedHttp, SixteenStreamClientsKeepTheirRateBesideOneThatNeverReads) {
  const json before = status_with_frames(1);
  // A client with a small receive window that asks for the stream and never reads it.
  HttpClient stalled(port_, 4096);
  ASSERT_FALSE(stalled.send_get("/stream.mjpg"));
  std::this_thread::sleep_for(1s);
  constexpr int kClients = 16;
  std::vector<int> received(kClients, 0);
  std::vector<std::thread> readers;
  const auto until = std::chrono::steady_clock::now() + 6s;
  for (int c = 0; c < kClients; ++c) {
    readers.emplace_back([&, c] {
      HttpClient client(port_);
      if (client.send_get("/stream.mjpg")) return;
      auto head = client.read_stream_head();
      if (head.status != 200) return;
      while (std::chrono::steady_clock::now() < until && client.read_part("echosliceframe")) {
        ++received[static_cast<std::size_t>(c)];
      }
    });
  }
  for (auto& reader : readers) reader.join();
  const json after = status_with_frames(0);
  // 10 scans/s give up to 10 frames/s; 6 s on a loaded 2-core machine: at least 1/s each.
  for (int c = 0; c < kClients; ++c)
    EXPECT_GE(received[static_cast<std::size_t>(c)], 6) << "client " << c;
  EXPECT_GE(after["frames"]["rendered"].get<int>(), before["frames"]["rendered"].get<int>() + 20)
      << after.dump(2);
  // The readers' connections end (each noticed at its next frame); the stalled one stays.
  json last = after;
  for (int i = 0; i < 200 && last["http"]["stream_clients"].get<int>() != 1; ++i) {
    std::this_thread::sleep_for(50ms);
    last = status_with_frames(0);
  }
  EXPECT_EQ(last["http"]["stream_clients"].get<int>(), 1) << last.dump(2);
}

// The browser viewer's files as they are in daemon/web/, byte for byte: embedded at build
// time, so a daemon run from anywhere serves them (the test's working directory is not the
// source tree's).
TEST_F(EchoslicedHttp, ServesTheBrowserViewerEmbeddedFromDaemonWeb) {
  const auto file = [](const char* name) {
    std::ifstream in(std::filesystem::path(ECHOSLICE_WEB_DIR) / name, std::ios::binary);
    EXPECT_TRUE(in) << ECHOSLICE_WEB_DIR << "/" << name;
    return std::string(std::istreambuf_iterator<char>(in), {});
  };
  HttpClient client(port_);
  for (const char* target : {"/", "/index.html", "/?token=abc"}) {
    auto page = client.get(target);
    ASSERT_EQ(page.status, 200u) << target << ": " << page.error << page.body;
    EXPECT_EQ(page.headers["content-type"], "text/html; charset=utf-8") << target;
    EXPECT_EQ(page.headers["cache-control"], "no-store") << target;
    EXPECT_EQ(page.body, file("viewer.html")) << target;
  }
  auto script = client.get("/viewer.js");
  ASSERT_EQ(script.status, 200u) << script.error;
  EXPECT_EQ(script.headers["content-type"], "text/javascript; charset=utf-8");
  EXPECT_EQ(script.body, file("viewer.js"));
  auto style = client.get("/viewer.css");
  ASSERT_EQ(style.status, 200u) << style.error;
  EXPECT_EQ(style.headers["content-type"], "text/css; charset=utf-8");
  EXPECT_EQ(style.body, file("viewer.css"));
  // What the page loads is what the server serves: no other origin, no file left out.
  const std::string html = file("viewer.html");
  EXPECT_THAT(html, HasSubstr(R"(src="/viewer.js")"));
  EXPECT_THAT(html, HasSubstr(R"(href="/viewer.css")"));
  // Nothing from another host (a CDN): the page must work on a LAN with no internet.
  EXPECT_THAT(html, ::testing::Not(HasSubstr("://")));
  EXPECT_THAT(file("viewer.js"), ::testing::Not(HasSubstr("://")));
}

TEST_F(EchoslicedHttp, AnswersUnknownPathsOtherMethodsAndOversizedHeadersWith4xxAndCarriesOn) {
  {
    HttpClient client(port_);
    auto reply = client.get("/nope");
    EXPECT_EQ(reply.status, 404u) << reply.error;
    EXPECT_THAT(reply.body, HasSubstr("(served: /, /index.html,"));  // what is served
    EXPECT_THAT(reply.body, HasSubstr("/stream.mjpg"));
  }
  {
    HttpClient client(port_);
    ASSERT_FALSE(client.send("POST /health HTTP/1.1\r\nHost: x\r\nContent-Length: 0\r\n\r\n"));
    auto reply = client.read_reply();
    EXPECT_EQ(reply.status, 405u) << reply.error;
    EXPECT_EQ(reply.headers["allow"], "GET");
  }
  {
    HttpClient client(port_);
    ASSERT_FALSE(client.send(
        "GET /health HTTP/1.1\r\nHost: x\r\nX-Big: " + std::string(10000, 'a') + "\r\n\r\n"));
    auto reply = client.read_reply();
    EXPECT_EQ(reply.status, 431u) << reply.error;
  }
  {
    HttpClient client(port_);
    ASSERT_FALSE(client.send("NOT HTTP AT ALL\r\n\r\n"));
    auto reply = client.read_reply();
    EXPECT_EQ(reply.status, 400u) << reply.error;
  }
  HttpClient client(port_);
  auto health = client.get("/health");
  EXPECT_EQ(health.status, 200u) << health.error;
  const json status = json::parse(client.get("/status").body);
  EXPECT_GE(status["http"]["bad_requests"].get<int>(), 4);
}

// Mean absolute difference of two decoded images of one size, in [0, 1] per channel.
double mean_difference(const Decoded& a, const Decoded& b) {
  EXPECT_EQ(a.pixels.size(), b.pixels.size());
  double sum = 0.0;
  for (std::size_t i = 0; i < std::min(a.pixels.size(), b.pixels.size()); ++i) {
    sum += std::abs(a.pixels[i] - b.pixels[i]);
  }
  return sum / static_cast<double>(std::max<std::size_t>(1, a.pixels.size()));
}

// The next frame over the WebSocket rendered with at least `version` of the settings.
std::optional<Decoded> ws_frame(testing::WebSocketClient& ws, const testing::TempDir& dir,
                                std::uint64_t version, json* header_out = nullptr) {
  for (int i = 0; i < 200; ++i) {
    const auto message = ws.read();
    if (!message.error.empty()) {
      ADD_FAILURE() << "websocket: " << message.error;
      return std::nullopt;
    }
    const json header = json::parse(message.data, nullptr, false);
    if (!message.text || !header.is_object() || header.value("type", "") != "frame") continue;
    const auto jpeg = ws.read();
    if (header["settings_version"].get<std::uint64_t>() < version) continue;
    if (header_out) *header_out = header;
    return decode(dir, jpeg.data, ".jpg");
  }
  ADD_FAILURE() << "no frame of settings version " << version << " in 200 messages";
  return std::nullopt;
}

// Fish schools over the WebSocket: each frame header lists the open schools and what happened
// to schools since the frame before (docs/protocol.md, "WebSocket"). The synthetic sonar's
// circle of 64 pings (seed 1) passes schools: a client reading every frame sees one open and
// grow in the headers, and /status and /metrics report the closed ones alike.
TEST(EchoslicedSchools, FrameHeadersOverTheWebSocketCarryTheSchoolsAndTheirEvents) {
  testing::TempDir dir;
  ChildProcess daemon(
      daemon_args(dir,
                  {"--source", R"({type = "synthetic", kind = "sonar", rate_hz = 10, count = 64,)"
                               R"( scans_per_lap = 64})"}),
      dir / "log.txt");
  const std::uint16_t port = http_port(dir, daemon);
  ASSERT_NE(port, 0) << daemon.output();
  testing::WebSocketClient ws(port, "/ws");
  ASSERT_FALSE(ws.error()) << ws.error().message();
  std::set<std::string> events;
  std::size_t headers_with_open_school = 0;
  for (auto deadline = std::chrono::steady_clock::now() + 60s;
       std::chrono::steady_clock::now() < deadline;) {
    const auto message = ws.read();
    ASSERT_TRUE(message.error.empty()) << message.error;
    if (!message.text) continue;
    const json header = json::parse(message.data, nullptr, false);
    if (!header.is_object() || header.value("type", "") != "frame") continue;
    ASSERT_TRUE(header["schools"].is_array()) << header.dump();
    ASSERT_TRUE(header["school_events"].is_array()) << header.dump();
    for (const json& school : header["schools"]) {
      EXPECT_EQ(school["open"], true);
      EXPECT_GE(school["volume_m3"].get<double>(), 0.0);
      ++headers_with_open_school;
    }
    for (const json& event : header["school_events"]) {
      events.insert(event["event"].get<std::string>());
      EXPECT_TRUE(event["school"].contains("id")) << event.dump();
    }
    const json status = json::parse(HttpClient(port).get("/status").body);
    if (status["schools"]["closed"].get<int>() >= 1) break;
  }
  EXPECT_TRUE(events.contains("opened")) << "events seen: " << events.size();
  EXPECT_TRUE(events.contains("grown"));
  EXPECT_GT(headers_with_open_school, 0u);
  const json status = json::parse(HttpClient(port).get("/status").body);
  const int closed = status["schools"]["closed"].get<int>();
  EXPECT_GE(closed, 1) << status["schools"].dump(2);
  ASSERT_FALSE(status["schools"]["list"].empty());
  const std::string metrics = HttpClient(port).get("/metrics").body;
  EXPECT_THAT(metrics,
              HasSubstr(fmt::format("echoslice_schools_total{{event=\"closed\"}} {}", closed)));
  EXPECT_THAT(metrics, HasSubstr("# TYPE echoslice_schools_open gauge"));
}

// A survey that stops growing (40 pings, then none), so that a frame changes only because a
// command changed the settings: a command alone must bring a new frame, rendered with it.
TEST(EchoslicedControl, CommandsOverTheWebSocketAndPostChangeTheNextFramesAndTheStatus) {
  testing::TempDir dir;
  ChildProcess daemon(
      daemon_args(
          dir, {"--source", R"({type = "synthetic", kind = "sonar", rate_hz = 40, count = 40})"}),
      dir / "log.txt");
  const std::uint16_t port = http_port(dir, daemon);
  ASSERT_NE(port, 0) << daemon.output();
  json status;
  for (auto deadline = std::chrono::steady_clock::now() + 60s;
       std::chrono::steady_clock::now() < deadline;) {
    status = json::parse(HttpClient(port).get("/status").body);
    if (status["store"]["stored"] == 40 && status["queue"]["queued"] == 0) break;
    std::this_thread::sleep_for(50ms);
  }
  ASSERT_EQ(status["store"]["stored"], 40) << status.dump(2);
  EXPECT_EQ(status["controls"]["camera"], "default");

  testing::WebSocketClient ws(port, "/ws");
  ASSERT_FALSE(ws.error()) << ws.error().message();
  json before_header;
  const auto before = ws_frame(ws, dir, 0, &before_header);
  ASSERT_TRUE(before);
  // Once every scan is in, frames wait for a reason: none comes for half a second.
  std::this_thread::sleep_for(500ms);
  const std::uint64_t frames_before =
      json::parse(HttpClient(port).get("/status").body)["frames"]["rendered"];

  ASSERT_FALSE(ws.send_text(R"({"camera": {"orbit_deg": [90, 0]}})"));
  std::optional<Decoded> orbited;
  json orbited_header;
  for (int i = 0; i < 10 && !orbited; ++i) {
    const auto message = ws.read();
    ASSERT_TRUE(message.error.empty()) << message.error;
    if (!message.text) continue;  // the image after a frame header
    const json header = json::parse(message.data, nullptr, false);
    if (header.is_object() && header.value("type", "") == "reply") {
      ASSERT_EQ(header["ok"], true) << header.dump();
      EXPECT_EQ(header["version"], 1);
      orbited = ws_frame(ws, dir, 1, &orbited_header);
    }
  }
  ASSERT_TRUE(orbited) << daemon.output();
  EXPECT_EQ(orbited_header["settings_version"], 1);
  EXPECT_GT(orbited_header["number"].get<std::uint64_t>(),
            before_header["number"].get<std::uint64_t>());
  // Seen from 90° round, the school and the fans lie elsewhere. Encoding is deterministic,
  // so an unchanged frame would differ by 0; the orbit measured 0.033 (96 × 64, 32 planes).
  EXPECT_GT(mean_difference(*before, *orbited), 0.01);
  ::testing::Test::RecordProperty("orbit_mean_difference",
                                  std::to_string(mean_difference(*before, *orbited)));

  // POST: a threshold above every echo leaves only the background (black).
  HttpClient client(port);
  const auto reply =
      client.post("/control", R"({"set": {"render.threshold": 1.0, "measures.legend": false,
                                          "render.colour_scale": false}})");
  ASSERT_EQ(reply.status, 200u) << reply.body;
  const auto empty = ws_frame(ws, dir, 2);
  ASSERT_TRUE(empty);
  const float brightest = *std::max_element(empty->pixels.begin(), empty->pixels.end());
  EXPECT_LT(brightest, 0.05f) << "a threshold of 1 leaves nothing but the black background";

  status = json::parse(HttpClient(port).get("/status").body);
  EXPECT_EQ(status["controls"]["version"], 2);
  EXPECT_EQ(status["controls"]["camera"], "explicit");
  EXPECT_EQ(status["controls"]["render.threshold"], 1.0);
  EXPECT_EQ(status["control"]["accepted"], 2);
  EXPECT_EQ(status["frames"]["settings_version"], 2);
  EXPECT_GE(status["frames"]["rendered"].get<std::uint64_t>(), frames_before + 2);
  EXPECT_EQ(status["store"]["stored"], 40);  // no scan came: the commands alone made frames
  daemon.signal(SIGTERM);
  EXPECT_EQ(daemon.wait(30s), 0) << daemon.output();
}

TEST(EchoslicedHttpStartUp, AnHttpPortInUseIsAStartUpErrorNamingTheKeyAndAddress) {
  boost::asio::io_context context;
  boost::asio::ip::tcp::acceptor taken(context, {boost::asio::ip::make_address("127.0.0.1"), 0});
  const std::string port = std::to_string(taken.local_endpoint().port());
  const auto result = testing::run_command(testing::quoted(ECHOSLICED_PATH) +
                                           " --set output.frame_file= --set render.width=96 --set "
                                           "render.height=64 --set http.listen=127.0.0.1:" +
                                           port);
  EXPECT_EQ(result.exit_status, 2) << result.output;
  EXPECT_THAT(result.output, HasSubstr("http.listen: cannot listen on 127.0.0.1:" + port));
}

}  // namespace
}  // namespace echoslice

namespace echoslice {
namespace {

// The final frame of a finite survey once the daemon has nothing left to render: waits for
// the status to say the newest frame is exact, then takes /frame.png and its headers.
struct FinalFrame {
  json status;
  std::string png;
  std::string quality_header;
};

FinalFrame final_frame(const testing::TempDir& dir, const std::string& budget_ms) {
  // A fixed camera and window: what a still scene's frame shows does not depend on the
  // frames before it.
  ChildProcess daemon(
      daemon_args(dir, {"--set", "daemon.frame_budget_ms=" + budget_ms, "--set",
                        "camera.follow=false", "--set", "render.window=[0.3, 1.0]", "--source",
                        R"({type = "synthetic", kind = "sonar", rate_hz = 40, count = 30})"}),
      dir / ("log-" + budget_ms + ".txt"));
  const std::uint16_t port = http_port(dir, daemon);
  FinalFrame final;
  if (port == 0) {
    ADD_FAILURE() << daemon.output();
    return final;
  }
  const auto deadline = std::chrono::steady_clock::now() + 60s;
  while (std::chrono::steady_clock::now() < deadline) {
    HttpClient client(port);
    auto reply = client.get("/status");
    if (reply.status == 200) {
      final.status = json::parse(reply.body);
      const json& frames = final.status["frames"];
      // Every scan stored and in a rendered frame, the newest frame exact.
      const auto rendered = frames["rendered"].get<std::uint64_t>();
      if (final.status["store"]["stored"] == 30 && frames["quality"]["exact"] == true &&
          rendered > 0 && rendered + frames["scans_without_own_frame"].get<std::uint64_t>() >= 30) {
        auto png = HttpClient(port).get("/frame.png");
        // The frame served is that newest one (else a newer one is on its way).
        if (png.status == 200 && png.headers["x-frame-number"] == std::to_string(rendered) &&
            png.headers["x-frame-quality"].rfind("level=0 exact=1 ", 0) == 0) {
          final.png = png.body;
          final.quality_header = png.headers["x-frame-quality"];
          break;
        }
      }
    }
    std::this_thread::sleep_for(50ms);
  }
  daemon.signal(SIGTERM);
  EXPECT_EQ(daemon.wait(30s), 0) << daemon.output();
  return final;
}

// A budget of 1 ms cannot be met: every live frame is degraded, and each says so; once the
// survey is still, the last frame is exact — bit for bit the final frame of a daemon without
// a budget (the same scans, settings and camera).
TEST(EchoslicedFrameBudget, DegradedFramesSaySoAndAStillSceneEndsOnTheExactImage) {
  testing::TempDir dir;
  const FinalFrame budgeted = final_frame(dir, "1");
  ASSERT_FALSE(budgeted.png.empty()) << "no exact frame in 60 s: " << budgeted.status.dump(2);
  EXPECT_THAT(budgeted.quality_header, ::testing::StartsWith("level=0 exact=1 planes="));
  EXPECT_THAT(budgeted.quality_header, HasSubstr("refining=1 budget_ms=1"));
  const json& frames = budgeted.status["frames"];
  std::uint64_t degraded = 0;
  for (std::size_t level = 1; level < frames["at_level"].size(); ++level) {
    degraded += frames["at_level"][level].get<std::uint64_t>();
  }
  EXPECT_GE(degraded, 1u) << frames.dump(2);
  EXPECT_EQ(frames["quality"]["budget_ms"], 1.0);
  EXPECT_EQ(frames["quality"]["refining"], true);

  testing::TempDir other;  // its own status file and log, which say the port
  const FinalFrame unbudgeted = final_frame(other, "0");
  ASSERT_FALSE(unbudgeted.png.empty()) << unbudgeted.status.dump(2);
  EXPECT_THAT(unbudgeted.quality_header, HasSubstr("refining=0 budget_ms=0"));
  const auto a = decode(dir, budgeted.png, ".png");
  const auto b = decode(dir, unbudgeted.png, ".png");
  ASSERT_TRUE(a && b);
  EXPECT_EQ(a->width, kWidth);
  EXPECT_EQ(a->height, kHeight);
  EXPECT_EQ(a->pixels, b->pixels) << "the still scene's frame is the configured image";
}

}  // namespace
}  // namespace echoslice
