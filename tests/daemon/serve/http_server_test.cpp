// HttpServer in process, without a renderer: frames of known pixels published into the
// latest-frame slot by the test, fetched by real clients on loopback and decoded by
// OpenImageIO.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <optional>
#include <thread>
#include <vector>

#include <OpenImageIO/imagebuf.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <spdlog/sinks/ringbuffer_sink.h>
#include <spdlog/spdlog.h>
#include <boost/asio.hpp>
#include <nlohmann/json.hpp>

#include "clients/http_client.hpp"
#include "echoslice/daemon/serve/http_server.hpp"
#include "fixtures/temp_dir.hpp"
#include "process/descriptor_exhaustion.hpp"
#include "reference/pattern_frame.hpp"

namespace echoslice::daemon {
namespace {

using echoslice::testing::HttpClient;
using echoslice::testing::TempDir;
using ::testing::HasSubstr;
using namespace std::chrono_literals;

constexpr std::uint32_t kWidth = 40;
constexpr std::uint32_t kHeight = 24;

std::shared_ptr<const Frame> pattern_frame(std::uint64_t number) {
  return testing::pattern_frame(number, {kWidth, kHeight});
}

// The 8-bit channels OpenImageIO decodes from `bytes` (written to a file as a client would).
std::optional<std::vector<std::uint8_t>> decode(const TempDir& dir, const std::string& bytes,
                                                const std::string& name, int& channels) {
  const auto file = dir / name;
  std::ofstream(file, std::ios::binary) << bytes;
  OIIO::ImageBuf image(file.string());
  if (!image.read(0, 0, true, OIIO::TypeDesc::UINT8)) {
    ADD_FAILURE() << file << ": " << image.geterror();
    return std::nullopt;
  }
  EXPECT_EQ(image.spec().width, static_cast<int>(kWidth));
  EXPECT_EQ(image.spec().height, static_cast<int>(kHeight));
  channels = image.spec().nchannels;
  std::vector<std::uint8_t> pixels(std::size_t{kWidth} * kHeight *
                                   static_cast<std::size_t>(channels));
  image.get_pixels(image.roi(), OIIO::TypeDesc::UINT8, pixels.data());
  return pixels;
}

DaemonStatus one_source() {
  DaemonStatus status;
  SourceStatus source;
  source.description = R"(tcp listen 127.0.0.1:5600 "quoted")";
  source.accepted = 7;
  status.sources.push_back(source);
  status.frames = 3;
  return status;
}

HttpConfig loopback_any_port(std::uint32_t max_clients = 64) {
  HttpConfig config;
  config.port = 0;
  config.max_clients = max_clients;
  return config;
}

TEST(HttpServer, AnswersBeforeTheFirstFrameThenServesItLosslessAsPngAndCloseAsJpeg) {
  TempDir dir;
  LatestFrame frames;
  HttpServer server(loopback_any_port(), frames, one_source);
  EXPECT_EQ(server.url(), "http://127.0.0.1:" + std::to_string(server.port()) + "/");
  HttpClient client(server.port());
  auto early = client.get("/frame.jpg");
  EXPECT_EQ(early.status, 503u) << early.error;
  EXPECT_THAT(early.body, HasSubstr("no frame rendered yet"));

  frames.publish(pattern_frame(1));
  auto png = client.get("/frame.png");
  ASSERT_EQ(png.status, 200u) << png.error << png.body;
  EXPECT_EQ(png.headers["x-frame-number"], "1");
  EXPECT_EQ(png.headers["x-scan-time-range"], "10.000000 11.000000");
  int channels = 0;
  const auto lossless = decode(dir, png.body, "frame.png", channels);
  ASSERT_TRUE(lossless);
  ASSERT_EQ(channels, 4);
  EXPECT_EQ(*lossless, pattern_frame(1)->image.pixels);  // PNG: bit-exact

  auto jpeg = client.get("/frame.jpg");
  ASSERT_EQ(jpeg.status, 200u) << jpeg.error << jpeg.body;
  const auto lossy = decode(dir, jpeg.body, "frame.jpg", channels);
  ASSERT_TRUE(lossy);
  ASSERT_EQ(channels, 3);
  // JPEG at quality 85 on a smooth gradient (4:2:0 chroma): mean error ≤ 3, max ≤ 24 per channel.
  const auto reference = pattern_frame(1);
  const auto& expected = reference->image.pixels;
  double total = 0.0;
  int worst = 0;
  for (std::size_t i = 0; i < std::size_t{kWidth} * kHeight; ++i) {
    for (std::size_t c = 0; c < 3; ++c) {
      const int error = std::abs(int{(*lossy)[3 * i + c]} - int{expected[4 * i + c]});
      total += error;
      worst = std::max(worst, error);
    }
  }
  EXPECT_LE(total / (3.0 * kWidth * kHeight), 3.0);
  EXPECT_LE(worst, 24);
}

TEST(HttpServer, EncodesEachFrameOnceForEveryStreamClientAndSendsEachTheNewest) {
  LatestFrame frames;
  HttpServer server(loopback_any_port(), frames, one_source);
  frames.publish(pattern_frame(1));
  constexpr int kClients = 4;
  std::vector<std::unique_ptr<HttpClient>> clients;
  for (int c = 0; c < kClients; ++c) {
    clients.push_back(std::make_unique<HttpClient>(server.port()));
    ASSERT_FALSE(clients.back()->send_get("/stream.mjpg"));
    ASSERT_EQ(clients.back()->read_stream_head().status, 200u);
    const auto part = clients.back()->read_part("echosliceframe");
    ASSERT_TRUE(part);
    EXPECT_EQ(part->headers.at("x-frame-number"), "1");
  }
  EXPECT_EQ(server.status().jpeg_encoded, 1u);
  for (std::uint64_t number = 2; number <= 4; ++number) {
    frames.publish(pattern_frame(number));
    for (auto& client : clients) {
      const auto part = client->read_part("echosliceframe");
      ASSERT_TRUE(part);
      EXPECT_EQ(part->headers.at("x-frame-number"), std::to_string(number));
    }
    EXPECT_EQ(server.status().jpeg_encoded, number);  // once, for all four
  }
  EXPECT_EQ(server.status().stream_clients, 4u);
  clients.clear();
  // Both counts fall as the server notices the closed connections (later under TSan).
  for (int i = 0; i < 500 && (server.status().stream_clients > 0 || server.status().clients > 0);
       ++i)
    std::this_thread::sleep_for(10ms);
  EXPECT_EQ(server.status().stream_clients, 0u);
  EXPECT_EQ(server.status().clients, 0u);
}

using testing::noise_frame;

TEST(HttpServer, ASlowStreamClientSkipsFramesAndDoesNotHoldAFastOne) {
  LatestFrame frames;
  HttpServer server(loopback_any_port(), frames, one_source);
  HttpClient slow(server.port(), 4096);  // a small receive window: the server's writes wait
  HttpClient fast(server.port());
  for (HttpClient* client : {&slow, &fast}) {
    ASSERT_FALSE(client->send_get("/stream.mjpg"));
    ASSERT_EQ(client->read_stream_head().status, 200u);
  }
  for (std::uint64_t number = 1; number <= 6; ++number) {
    frames.publish(noise_frame(number));
    const auto part = fast.read_part("echosliceframe");  // every one, while `slow` reads none
    ASSERT_TRUE(part) << "frame " << number;
    EXPECT_EQ(part->headers.at("x-frame-number"), std::to_string(number));
  }
  // The slow client was sent frames while the socket buffers took them; once a write waited,
  // it was sent the newest after that: frames in between were skipped, not queued.
  std::vector<std::uint64_t> numbers;
  while (numbers.size() < 6 && (numbers.empty() || numbers.back() < 6)) {
    const auto part = slow.read_part("echosliceframe");
    ASSERT_TRUE(part);
    numbers.push_back(std::stoull(part->headers.at("x-frame-number")));
  }
  EXPECT_EQ(numbers.back(), 6u);
  EXPECT_LT(numbers.size(), 6u) << "no frame skipped: " << ::testing::PrintToString(numbers);
  EXPECT_TRUE(std::is_sorted(numbers.begin(), numbers.end()));
  EXPECT_EQ(server.status().jpeg_encoded, 6u);
}

TEST(HttpServer, AClientKilledMidFrameIsDroppedAndTheOthersKeepStreaming) {
  LatestFrame frames;
  HttpServer server(loopback_any_port(), frames, one_source);
  HttpClient killed(server.port());
  HttpClient kept(server.port());
  for (HttpClient* client : {&killed, &kept}) {
    ASSERT_FALSE(client->send_get("/stream.mjpg"));
    ASSERT_EQ(client->read_stream_head().status, 200u);
  }
  frames.publish(noise_frame(1));  // megabytes of JPEG: the part is still being sent
  ASSERT_TRUE(killed.read_at_least(1000));
  killed.reset_connection();
  for (std::uint64_t number = 1; number <= 4; ++number) {
    if (number > 1) frames.publish(noise_frame(number));
    const auto part = kept.read_part("echosliceframe");
    ASSERT_TRUE(part) << "frame " << number;
    EXPECT_EQ(part->headers.at("x-frame-number"), std::to_string(number));
  }
  // The reset reached the server as a failed write: the connection is gone from its count.
  const auto deadline = std::chrono::steady_clock::now() + 10s;
  while (server.status().stream_clients != 1 && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(10ms);
  EXPECT_EQ(server.status().stream_clients, 1u);
  EXPECT_EQ(server.status().clients, 1u);
  // And a new client is served as before.
  HttpClient later(server.port());
  const auto reply = later.get("/frame.jpg");
  EXPECT_EQ(reply.status, 200u) << reply.error;
}

TEST(HttpServer, RefusesClientsOverTheLimitAndServesStatusAndMetrics) {
  LatestFrame frames;
  HttpServer server(loopback_any_port(2), frames, one_source);
  HttpClient first(server.port());
  HttpClient second(server.port());
  EXPECT_EQ(first.get("/health").status, 200u);
  EXPECT_EQ(second.get("/health").status, 200u);
  {
    HttpClient third(server.port());
    const auto refused = third.get("/health");
    EXPECT_EQ(refused.status, 503u) << refused.error;
    EXPECT_THAT(refused.body, HasSubstr("http.max_clients = 2"));
  }
  EXPECT_EQ(server.status().refused_clients, 1u);
  auto status = first.get("/status");
  ASSERT_EQ(status.status, 200u);
  const auto json = nlohmann::json::parse(status.body);
  EXPECT_EQ(json["sources"][0]["accepted"], 7);
  EXPECT_EQ(json["http"]["clients"], 2);
  auto metrics = second.get("/metrics");
  ASSERT_EQ(metrics.status, 200u);
  // The label value quoted as the exposition format says: \" for a double quote.
  EXPECT_THAT(
      metrics.body,
      HasSubstr(
          R"(echoslice_source_accepted_total{index="0",source="tcp listen 127.0.0.1:5600 \"quoted\""} 7)"));
  EXPECT_THAT(metrics.body, HasSubstr("# TYPE echoslice_http_clients gauge\necho"
                                      "slice_http_clients 2\n"));
}

// A request on a plain socket, and its status line read with a deadline (no io_context: this
// runs with descriptors exhausted).
std::string status_line(boost::asio::ip::tcp::socket& socket, std::chrono::milliseconds timeout) {
  ::timeval tv{static_cast<time_t>(timeout.count() / 1000),
               static_cast<suseconds_t>(timeout.count() % 1000 * 1000)};
  ::setsockopt(socket.native_handle(), SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  std::string reply;
  char buffer[512];
  while (reply.find("\r\n") == std::string::npos) {
    const ssize_t n = ::recv(socket.native_handle(), buffer, sizeof buffer, 0);
    if (n <= 0) return reply;
    reply.append(buffer, static_cast<std::size_t>(n));
  }
  return reply.substr(0, reply.find("\r\n"));
}

void send_health_request(boost::asio::ip::tcp::socket& socket) {
  const std::string request = "GET /health HTTP/1.1\r\nHost: localhost\r\n\r\n";
  boost::asio::write(socket, boost::asio::buffer(request));
}

TEST(HttpServer, OutOfDescriptorsItServesItsClientsLogsOnceAndTakesTheNextWhenOneFrees) {
  ECHOSLICE_SKIP_WITHOUT_SPARE_DESCRIPTORS();
  const auto log = std::make_shared<spdlog::sinks::ringbuffer_sink_mt>(256);
  spdlog::default_logger()->sinks().push_back(log);
  double cpu_share = 0.0;
  std::string waited_reply;
  std::uint64_t failures_logged = 0;
  {
    LatestFrame frames;
    HttpServer server(loopback_any_port(), frames, one_source);
    namespace asio = boost::asio;
    asio::io_context context;
    const asio::ip::tcp::endpoint to(asio::ip::make_address("127.0.0.1"), server.port());
    asio::ip::tcp::socket served(context);
    served.connect(to);
    send_health_request(served);
    ASSERT_EQ(status_line(served, 5000ms), "HTTP/1.1 200 OK");
    asio::ip::tcp::socket waiting(context);
    {
      testing::DescriptorExhaustion exhausted;
      exhausted.release(1);  // the client's socket: none is left for the server to accept it
      waiting.connect(to);
      send_health_request(waiting);
      const double cpu_before = testing::process_cpu_seconds();
      const auto begin = std::chrono::steady_clock::now();
      for (int i = 0; i < 4; ++i) {  // the client it has is answered meanwhile (keep-alive)
        send_health_request(served);
        EXPECT_EQ(status_line(served, 2000ms), "HTTP/1.1 200 OK");
        std::this_thread::sleep_for(500ms);
      }
      cpu_share = (testing::process_cpu_seconds() - cpu_before) /
                  std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
    }  // descriptors free again: the waiting client is taken and answered
    waited_reply = status_line(waiting, 5000ms);
  }
  spdlog::default_logger()->sinks().pop_back();
  // Spinning on accept would take a core: before, the acceptor retried at once, logging each.
  EXPECT_LT(cpu_share, testing::kPausedAcceptCpuShare)
      << "CPU share while descriptors were exhausted";
  EXPECT_EQ(waited_reply, "HTTP/1.1 200 OK");
  std::size_t recovered = 0;
  for (const std::string& line : log->last_formatted()) {
    if (line.find("http: accept failed: Too many open files") != std::string::npos) {
      ++failures_logged;
      EXPECT_THAT(line, HasSubstr("pausing 100 ms"));
    }
    recovered += line.find("http: accepting again after") != std::string::npos;
  }
  // One line per 10 s interval: the 2 s here make one.
  EXPECT_EQ(failures_logged, 1u);
  EXPECT_EQ(recovered, 1u);
}

TEST(HttpServer, APortInUseIsAStartUpErrorNamingTheKeyAndAddress) {
  LatestFrame frames;
  HttpServer first(loopback_any_port(), frames, one_source);
  HttpConfig same = loopback_any_port();
  same.port = first.port();
  try {
    HttpServer second(same, frames, one_source);
    ADD_FAILURE() << "a second server on port " << same.port;
  } catch (const std::runtime_error& error) {
    EXPECT_THAT(error.what(),
                HasSubstr("http.listen: cannot listen on 127.0.0.1:" + std::to_string(same.port)));
  }
}

}  // namespace
}  // namespace echoslice::daemon
