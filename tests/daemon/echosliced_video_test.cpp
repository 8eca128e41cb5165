// echosliced's H.264 video (output.rtsp, output.hls) with real clients: Debian's ffprobe and
// ffmpeg read the RTSP stream and the HLS playlist served at /hls/, decode the pictures
// (compared with the daemon's own frame) and print each SEI message's bytes (ffmpeg's
// trace_headers), from which the frame metadata is read back. A still survey, so that what
// the video shows is the frame /frame.png serves.

#include <signal.h>

#include <chrono>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <OpenImageIO/imagebuf.h>
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "clients/http_client.hpp"
#include "fixtures/temp_dir.hpp"
#include "process/child_process.hpp"
#include "process/daemon_http_port.hpp"
#include "process/run_command.hpp"

namespace echoslice {
namespace {

using nlohmann::json;
using testing::ChildProcess;
using testing::HttpClient;

using testing::run_command;
using namespace std::chrono_literals;

constexpr int kWidth = 160;
constexpr int kHeight = 96;
// The UUID the daemon marks its metadata with (docs/protocol.md, "Video"), as the document
// writes it.
constexpr const char* kUuid = "8e3b5c41-2f6a-4d17-9c52-e01d7a64b309";

bool have_ffmpeg() {
  return run_command("ffmpeg -version").exit_status == 0 &&
         run_command("ffprobe -version").exit_status == 0;
}

// The SEI user data ffmpeg's trace_headers printed with the daemon's UUID, as text (x264
// writes one of its own, its settings, on the first keyframe: a reader skips other UUIDs).
struct UserData {
  std::string uuid;
  std::string payload;
};

std::vector<UserData> user_data_in(const std::string& trace) {
  std::vector<UserData> found;
  std::istringstream lines(trace);
  std::string line;
  const std::regex uuid_byte(R"(uuid_iso_iec_11578\[(\d+)\]\s+[01]+ = (\d+))");
  const std::regex payload_byte(R"(user_data_payload_byte\[(\d+)\]\s+[01]+ = (\d+))");
  std::smatch match;
  while (std::getline(lines, line)) {
    if (std::regex_search(line, match, uuid_byte)) {
      const int index = std::stoi(match[1]);
      if (index == 0) found.push_back({});
      if (found.empty()) continue;
      found.back().uuid += fmt::format("{:02x}", std::stoi(match[2]));
      if (index == 3 || index == 5 || index == 7 || index == 9) found.back().uuid += '-';
    } else if (std::regex_search(line, match, payload_byte) && !found.empty()) {
      found.back().payload += static_cast<char>(std::stoi(match[2]));
    }
  }
  std::erase_if(found, [](const UserData& u) { return u.uuid != kUuid; });
  return found;
}

// The frames ffmpeg counted ("frame=   42" in its last progress line).
int frames_counted(const std::string& output) {
  const std::regex frame(R"(frame=\s*(\d+))");
  int last = -1;
  for (auto it = std::sregex_iterator(output.begin(), output.end(), frame);
       it != std::sregex_iterator(); ++it) {
    last = std::stoi((*it)[1]);
  }
  return last;
}

// A file of its own for each image: OpenImageIO caches what it read under the file's name.
std::vector<float> rgb_of_png(const std::string& bytes, const std::filesystem::path& folder) {
  static int count = 0;
  const auto file = folder / fmt::format("frame-{}.png", count++);
  std::ofstream(file, std::ios::binary) << bytes;
  OIIO::ImageBuf image(file.string());
  std::vector<float> rgb;
  if (!image.read(0, 0, true, OIIO::TypeDesc::FLOAT)) return rgb;
  const int w = image.spec().width, h = image.spec().height, n = image.spec().nchannels;
  std::vector<float> all(static_cast<std::size_t>(w * h * n));
  image.get_pixels(image.roi(), OIIO::TypeDesc::FLOAT, all.data());
  for (std::size_t i = 0; i < all.size(); i += static_cast<std::size_t>(n)) {
    rgb.insert(rgb.end(), {all[i], all[i + 1], all[i + 2]});
  }
  return rgb;
}

// The first video stream as ffprobe reads it from `url` (codec_name, width, height,
// r_frame_rate); null, with a test failure, when ffprobe fails.
json probe_video(const std::string& url, const std::string& options = {}) {
  const auto probe = run_command("timeout 30 ffprobe -v error " + options +
                                 " -select_streams v:0 -show_entries "
                                 "stream=codec_name,width,height,r_frame_rate -of json " +
                                 testing::quoted(url));
  EXPECT_EQ(probe.exit_status, 0) << probe.output;
  if (probe.exit_status != 0) return json();
  return json::parse(probe.output, nullptr, false)["streams"][0];
}

class EchoslicedVideo : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!have_ffmpeg()) GTEST_SKIP() << "ffmpeg/ffprobe not installed (Debian package ffmpeg)";
    daemon_ = std::make_unique<ChildProcess>(
        std::vector<std::string>{
            ECHOSLICED_PATH,
            "--set",
            fmt::format("render.width={}", kWidth),
            "--set",
            fmt::format("render.height={}", kHeight),
            "--set",
            "render.planes=32",
            "--set",
            "daemon.status_interval_s=0.1",
            "--set",
            "output.frame_file=",
            "--set",
            "output.status_file=" + (dir_ / "status.json").string(),
            "--set",
            "http.listen=127.0.0.1:0",
            "--set",
            "output.rtsp=127.0.0.1:0",
            "--set",
            "output.hls=" + (dir_ / "hls").string(),
            "--set",
            "output.video_keyframe_interval_s=1",
            "--set",
            "camera.eye=[-150, -150, 80]",
            "--set",
            "camera.target=[0, 0, -40]",
            "--source",
            R"({type = "synthetic", kind = "sonar", rate_hz = 40, count = 40})"},
        dir_ / "log.txt");
    port_ = testing::http_port(dir_, *daemon_);
    ASSERT_NE(port_, 0) << daemon_->output();
    // The survey stored, the source done, the still scene's exact frame rendered.
    const auto deadline = std::chrono::steady_clock::now() + 60s;
    while (std::chrono::steady_clock::now() < deadline) {
      const json s = status();
      if (!s.is_null() && s["store"]["stored"] == 40 && !s["sources"][0]["running"].get<bool>() &&
          s["frames"]["quality"]["exact"] == true && s.contains("video") &&
          s["video"]["pictures"].get<int>() > 10) {
        rtsp_ = s["video"]["rtsp"].get<std::string>();
        return;
      }
      std::this_thread::sleep_for(100ms);
    }
    FAIL() << "no still, exact frame and video within 60 s: " << status().dump(2)
           << daemon_->output();
  }
  void TearDown() override {
    if (!daemon_) return;
    daemon_->signal(SIGTERM);
    EXPECT_EQ(daemon_->wait(30s), 0) << daemon_->output();
  }
  json status() {
    HttpClient client(port_);
    const auto reply = client.get("/status");
    return reply.status == 200 ? json::parse(reply.body, nullptr, false) : json();
  }

  testing::TempDir dir_;
  std::unique_ptr<ChildProcess> daemon_;
  std::uint16_t port_ = 0;
  std::string rtsp_;
};

TEST_F(EchoslicedVideo, RtspIsTheRenderedFrameInH264WithItsMetadataInSei) {
  ASSERT_TRUE(std::regex_match(rtsp_, std::regex(R"(rtsp://127\.0\.0\.1:\d+/live)"))) << rtsp_;
  const json stream = probe_video(rtsp_, "-rtsp_transport tcp");
  ASSERT_TRUE(stream.is_object());
  EXPECT_EQ(stream["codec_name"], "h264");
  EXPECT_EQ(stream["width"], kWidth);
  EXPECT_EQ(stream["height"], kHeight);
  EXPECT_EQ(stream["r_frame_rate"], "10/1");  // daemon.max_frame_rate_hz

  // Twenty pictures decoded: the still frame, through H.264 at 500 kbit/s.
  const auto raw = dir_ / "rtsp.rgb";
  const auto decode = run_command(
      fmt::format("timeout 30 ffmpeg -v error -rtsp_transport tcp -i {} -frames:v 20 -f rawvideo "
                  "-pix_fmt rgb24 -y {}",
                  testing::quoted(rtsp_), testing::quoted(raw.string())));
  ASSERT_EQ(decode.exit_status, 0) << decode.output;
  std::ifstream in(raw, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::size_t picture = std::size_t{kWidth} * kHeight * 3;
  ASSERT_GE(bytes.size(), picture * 10) << "fewer than 10 pictures decoded";
  HttpClient client(port_);
  const auto png = client.get("/frame.png");
  ASSERT_EQ(png.status, 200u);
  const std::vector<float> rendered = rgb_of_png(png.body, dir_.path());
  ASSERT_EQ(rendered.size(), picture);
  double squared = 0.0;
  const std::size_t last = bytes.size() / picture * picture - picture;
  for (std::size_t i = 0; i < picture; ++i) {
    const double d = static_cast<unsigned char>(bytes[last + i]) / 255.0 - rendered[i];
    squared += d * d;
  }
  const double psnr = 10.0 * std::log10(1.0 / std::max(squared / picture, 1e-12));
  // 4:2:0 chroma and a rate cap: the issue's floor for decoded video against the frame.
  EXPECT_GE(psnr, 35.0) << "decoded RTSP picture against /frame.png";
  RecordProperty("rtsp_psnr_db", std::to_string(psnr));

  // Every picture carries the metadata of the frame it shows: here the still frame's.
  const auto trace = run_command(
      fmt::format("timeout 30 ffmpeg -v trace -rtsp_transport tcp -i {} -frames:v 5 -c copy -bsf:v "
                  "trace_headers -f null -",
                  testing::quoted(rtsp_)));
  ASSERT_EQ(trace.exit_status, 0) << trace.output.substr(0, 4000);
  const std::vector<UserData> sei = user_data_in(trace.output);
  ASSERT_GE(sei.size(), 5u) << "an SEI message a picture";
  const std::string range = png.headers.at("x-scan-time-range");
  for (const UserData& u : sei) {
    const json m = json::parse(u.payload, nullptr, false);
    ASSERT_TRUE(m.is_object()) << u.payload;
    EXPECT_EQ(std::to_string(m["frame"].get<std::uint64_t>()), png.headers.at("x-frame-number"));
    EXPECT_EQ(fmt::format("{:.6f} {:.6f}", m["scan_time_range"][0].get<double>(),
                          m["scan_time_range"][1].get<double>()),
              range);
    EXPECT_EQ(m["camera"]["eye"], json({-150.0, -150.0, 80.0}));
    EXPECT_EQ(m["camera"]["target"], json({0.0, 0.0, -40.0}));
    EXPECT_TRUE(m["camera"].contains("fov_deg"));
    EXPECT_TRUE(m["repeat"].get<bool>()) << "a still scene's pictures repeat its frame";
    EXPECT_EQ(m["quality"]["exact"], true);
  }
}

TEST_F(EchoslicedVideo, HlsIsServedAtSlashHlsAndDecodes) {
  // hlssink2 writes a segment a keyframe interval (1 s here): wait for three.
  const auto deadline = std::chrono::steady_clock::now() + 20s;
  while (std::chrono::steady_clock::now() < deadline &&
         !std::filesystem::exists(dir_ / "hls" / "segment00002.ts")) {
    std::this_thread::sleep_for(100ms);
  }
  HttpClient client(port_);
  const auto playlist = client.get("/hls/live.m3u8");
  ASSERT_EQ(playlist.status, 200u) << playlist.body;
  EXPECT_EQ(playlist.headers.at("content-type"), "application/vnd.apple.mpegurl");
  EXPECT_EQ(playlist.body.rfind("#EXTM3U", 0), 0u) << playlist.body;
  EXPECT_EQ(client.get("/hls/../status.json").status, 404u);
  EXPECT_EQ(client.get("/hls/segment1.mp4").status, 404u);
  const std::string url = fmt::format("http://127.0.0.1:{}/hls/live.m3u8", port_);
  // A live playlist (no #EXT-X-ENDLIST while the daemon runs): ffprobe reads its streams,
  // ffmpeg 2 s of it from the live edge.
  const json stream = probe_video(url);
  ASSERT_TRUE(stream.is_object());
  EXPECT_EQ(stream["codec_name"], "h264");
  EXPECT_EQ(stream["width"], kWidth);
  EXPECT_EQ(stream["height"], kHeight);
  const auto trace = run_command("timeout 30 ffmpeg -v trace -i " + testing::quoted(url) +
                                 " -t 2 -c copy -bsf:v trace_headers -f null -");
  ASSERT_EQ(trace.exit_status, 0) << trace.output.substr(0, 4000);
  EXPECT_GE(frames_counted(trace.output), 10) << "2 s at 10 pictures a second";
  const std::vector<UserData> sei = user_data_in(trace.output);
  ASSERT_GE(sei.size(), 10u) << "an SEI message a picture";
  for (const UserData& u : sei) {
    EXPECT_TRUE(json::parse(u.payload, nullptr, false).contains("frame")) << u.payload;
  }
}

TEST_F(EchoslicedVideo, AFrameOfAnotherSizeIsScaledIntoTheVideoWhichKeepsItsOwn) {
  const int pictures = status()["video"]["pictures"].get<int>();
  HttpClient client(port_);
  const auto reply =
      client.post("/control", R"({"set": {"render.width": 200, "render.height": 150}})");
  ASSERT_EQ(reply.status, 200u) << reply.body;
  // The still scene rendered again at the new size.
  const auto deadline = std::chrono::steady_clock::now() + 30s;
  bool resized = false;
  while (!resized && std::chrono::steady_clock::now() < deadline) {
    HttpClient again(port_);
    const auto png = again.get("/frame.png");
    resized = rgb_of_png(png.body, dir_.path()).size() == std::size_t{200} * 150 * 3;
    if (!resized) std::this_thread::sleep_for(100ms);
  }
  ASSERT_TRUE(resized) << "no 200 × 150 frame within 30 s";
  const auto decode = run_command(fmt::format(
      "timeout 30 ffmpeg -v error -rtsp_transport tcp -i {} -frames:v 10 -f rawvideo -pix_fmt "
      "rgb24 -y {}",
      testing::quoted(rtsp_), testing::quoted((dir_ / "resized.rgb").string())));
  ASSERT_EQ(decode.exit_status, 0) << decode.output;
  // Ten pictures at the video's own size: the new frames scaled into it.
  EXPECT_EQ(std::filesystem::file_size(dir_ / "resized.rgb"),
            std::uintmax_t{10} * kWidth * kHeight * 3);
  EXPECT_GT(status()["video"]["pictures"].get<int>(), pictures + 10);
}

TEST_F(EchoslicedVideo, SixteenRtspClientsAtOnceAndOneKilledCostsTheOthersNothing) {
  // Sixteen ffmpeg clients copying 3 s of the stream (no decoding: the 2 cores are shared).
  std::vector<std::unique_ptr<ChildProcess>> clients;
  for (int i = 0; i < 16; ++i) {
    clients.push_back(std::make_unique<ChildProcess>(
        std::vector<std::string>{"/usr/bin/ffmpeg", "-nostdin", "-rtsp_transport", "tcp", "-i",
                                 rtsp_, "-t", "3", "-c", "copy", "-f", "null", "-"},
        dir_ / fmt::format("client-{}.txt", i)));
  }
  // One more, killed mid-stream.
  ChildProcess killed({"/usr/bin/ffmpeg", "-nostdin", "-rtsp_transport", "tcp", "-i", rtsp_, "-c",
                       "copy", "-f", "null", "-"},
                      dir_ / "killed.txt");
  std::this_thread::sleep_for(1500ms);
  killed.signal(SIGKILL);
  (void)killed.wait(5s);
  for (int i = 0; i < 16; ++i) {
    const auto exit = clients[i]->wait(40s);
    ASSERT_TRUE(exit) << "client " << i << " did not finish";
    EXPECT_EQ(*exit, 0) << clients[i]->output();
    // 3 s at 10 pictures a second, from the first keyframe (at most 1 s in).
    EXPECT_GE(frames_counted(clients[i]->output()), 20) << clients[i]->output();
  }
  const json s = status();
  EXPECT_GE(s["video"]["rtsp_clients_total"].get<int>(), 17) << s["video"].dump();
}

TEST_F(EchoslicedVideo, TheDaemonStopsCleanlyWithAClientAttached) {
  ChildProcess client({"/usr/bin/ffmpeg", "-nostdin", "-rtsp_transport", "tcp", "-i", rtsp_, "-c",
                       "copy", "-f", "null", "-"},
                      dir_ / "client.txt");
  const auto deadline = std::chrono::steady_clock::now() + 20s;
  while (std::chrono::steady_clock::now() < deadline &&
         status()["video"]["rtsp_clients"].get<int>() < 1) {
    std::this_thread::sleep_for(100ms);
  }
  ASSERT_EQ(status()["video"]["rtsp_clients"], 1);
  daemon_->signal(SIGTERM);
  EXPECT_EQ(daemon_->wait(30s), 0) << daemon_->output();
  daemon_.reset();
  // The client sees the stream end and exits by itself.
  const auto exit = client.wait(30s);
  EXPECT_TRUE(exit.has_value()) << "ffmpeg still waiting after the daemon stopped";
}

}  // namespace
}  // namespace echoslice
