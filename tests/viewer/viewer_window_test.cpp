// echoslice-view as a user runs it, in a real window on an X server (Xvfb: ctest runs this
// under xvfb-run), driven by its script hook, on a synthetic survey that stops growing so
// that only the input changes the picture. The screenshots are the window as shown.

#include <cmath>
#include <fstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <nlohmann/json.hpp>

#include "clients/http_client.hpp"
#include "echoslice/io/core/rgba_image.hpp"
#include "fixtures/recordings.hpp"
#include "fixtures/shared_data.hpp"
#include "fixtures/temp_dir.hpp"
#include "process/child_process.hpp"
#include "process/daemon_http_port.hpp"
#include "reference/image_compare.hpp"
#include "reference/view_measures.hpp"

namespace echoslice {
namespace {

using namespace std::chrono_literals;
using testing::ChildProcess;

constexpr int kWidth = 320;
constexpr int kHeight = 180;

std::vector<std::string> viewer_args(const testing::TempDir& dir,
                                     const std::filesystem::path& script) {
  return {ECHOSLICE_VIEW_PATH,
          "--no-panel",
          "--width",
          std::to_string(kWidth),
          "--height",
          std::to_string(kHeight),
          "--set",
          "render.width=" + std::to_string(kWidth),
          "--set",
          "render.height=" + std::to_string(kHeight),
          "--set",
          "render.colour_scale=false",  // its labels would count as the survey's extent
          "--screenshots",
          dir.path().string(),
          "--source",
          R"({type = "synthetic", kind = "sonar", rate_hz = 60, count = 60})",
          "--script",
          script.string()};
}

// The box of pixels brighter than the black background: where the survey is drawn.
struct Extent {
  int x0 = kWidth, y0 = kHeight, x1 = -1, y1 = -1;
  int pixels = 0;
  int width() const { return x1 - x0 + 1; }
  int height() const { return y1 - y0 + 1; }
};

Extent bright_extent(const io::RgbaImage& image) {
  Extent e;
  for (std::uint32_t y = 0; y < image.height; ++y) {
    for (std::uint32_t x = 0; x < image.width; ++x) {
      const std::uint8_t* p = image.at(x, y);
      if (std::max({p[0], p[1], p[2]}) > 24) {
        ++e.pixels;
        e.x0 = std::min(e.x0, static_cast<int>(x));
        e.x1 = std::max(e.x1, static_cast<int>(x));
        e.y0 = std::min(e.y0, static_cast<int>(y));
        e.y1 = std::max(e.y1, static_cast<int>(y));
      }
    }
  }
  return e;
}

io::RgbaImage screenshot(const testing::TempDir& dir, const std::string& name) {
  auto image = io::read_image(dir / name);
  EXPECT_TRUE(image) << (image ? "" : image.error().message);
  if (!image) return {};
  EXPECT_EQ(image.value().width, static_cast<std::uint32_t>(kWidth));
  EXPECT_EQ(image.value().height, static_cast<std::uint32_t>(kHeight));
  return image.value();
}

TEST(ViewerWindow, ShowsTheSurveyOrbitsAwayAndBackAndZoomsOut) {
  testing::TempDir dir;
  const auto script = dir / "script.txt";
  std::ofstream(script) << "wait_scans 60\nwait_settled\nscreenshot a.png\n"
                           "drag left 60 90 310 90\nwait_settled\nscreenshot b.png\n"
                           "drag left 310 90 60 90\nwait_settled\nscreenshot c.png\n"
                           "scroll -3\nwait_settled\nscreenshot d.png\n"
                           "key s\nquit\n";
  ChildProcess viewer(viewer_args(dir, script), dir / "log.txt");
  const auto status = viewer.wait(180s);
  ASSERT_TRUE(status) << "the viewer did not finish its script in 180 s\n" << viewer.output();
  ASSERT_EQ(*status, 0) << viewer.output();
  const io::RgbaImage a = screenshot(dir, "a.png");
  const io::RgbaImage b = screenshot(dir, "b.png");
  const io::RgbaImage c = screenshot(dir, "c.png");
  const io::RgbaImage d = screenshot(dir, "d.png");

  // The survey is on screen: its pings cover a good part of the default framing.
  const Extent shown = bright_extent(a);
  EXPECT_GT(shown.pixels, kWidth * kHeight / 50) << "the first screenshot shows almost nothing";

  // 250 px at 0.4°/px turns the view 100° round: a different picture.
  const auto orbited = testing::difference(a, b, 24);
  EXPECT_GT(orbited.fraction_above, 0.02) << "max " << orbited.max << " mean " << orbited.mean;
  // And back again: the same camera, the same data, the same quality, so the same picture.
  // Not bit-exact: the eye comes back through two rotations in double precision, and a
  // sample position that moves by 1e-12 m can round the other way: a few levels at most.
  const auto returned = testing::difference(a, c, 8);
  if (returned.fraction_above > 0.001) testing::save_comparison("viewer-orbit-back", c, a);
  EXPECT_LE(returned.fraction_above, 0.001) << "max " << returned.max << " mean " << returned.mean;

  // Three notches of 1.15 out: the eye 1.52 times farther, so what lies about the target
  // looks about 1.52 times smaller (perspective: parts nearer the eye shrink a little more,
  // farther ones less). Outwards, because the default framing fills the view: zooming in
  // would push the survey past the frame's edges.
  const Extent before = bright_extent(c);
  const Extent after = bright_extent(d);
  const double shrink = static_cast<double>(before.height()) / std::max(1, after.height());
  EXPECT_GT(shrink, 1.3) << before.height() << " → " << after.height() << " px high";
  EXPECT_LT(shrink, 1.8) << before.height() << " → " << after.height() << " px high";
  RecordProperty("shown_pixels", shown.pixels);
  RecordProperty("orbited_fraction", std::to_string(orbited.fraction_above));
  RecordProperty("returned_fraction", std::to_string(returned.fraction_above));
  RecordProperty("returned_max", returned.max);
  RecordProperty("zoom_shrink", std::to_string(shrink));

  // The s key wrote a screenshot of its own, named by the time.
  int saved = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir.path())) {
    saved += entry.path().filename().string().starts_with("echoslice-") ? 1 : 0;
  }
  EXPECT_EQ(saved, 1) << viewer.output();
}

// Remote mode: the daemon renders, the viewer shows its frames (JPEG over /ws) and its
// drag reaches the daemon as commands.
TEST(ViewerWindow, RemoteModeShowsTheDaemonsFramesAndSendsItsCommands) {
  testing::TempDir dir;
  ChildProcess daemon(
      {ECHOSLICED_PATH, "--set", "render.width=" + std::to_string(kWidth), "--set",
       "render.height=" + std::to_string(kHeight), "--set", "daemon.status_interval_s=0.2", "--set",
       "output.frame_file=", "--set", "output.status_file=" + (dir / "status.json").string(),
       "--set", "http.listen=127.0.0.1:0", "--source",
       R"({type = "synthetic", kind = "sonar", rate_hz = 60, count = 60})"},
      dir / "daemon.txt");
  const std::uint16_t port = testing::http_port(dir, daemon);
  ASSERT_NE(port, 0) << daemon.output();
  const auto script = dir / "script.txt";
  std::ofstream(script) << "wait_scans 60\nwait_settled\nscreenshot a.png\n"
                           "drag left 60 90 310 90\nwait_settled\nscreenshot b.png\nquit\n";
  ChildProcess viewer(
      {ECHOSLICE_VIEW_PATH, "--no-panel", "--width", std::to_string(kWidth), "--height",
       std::to_string(kHeight), "--connect", "http://127.0.0.1:" + std::to_string(port) + "/",
       "--script", script.string()},
      dir / "viewer.txt");
  const auto status = viewer.wait(180s);
  ASSERT_TRUE(status) << "the viewer did not finish its script in 180 s\n" << viewer.output();
  ASSERT_EQ(*status, 0) << viewer.output() << daemon.output();
  const io::RgbaImage a = screenshot(dir, "a.png");
  const io::RgbaImage b = screenshot(dir, "b.png");

  // The daemon's own frame now (lossless PNG) is what the viewer showed last, through JPEG:
  // within JPEG's error (quality 85 on a dark frame with sharp pings: a few levels on
  // average, edges more).
  testing::HttpClient client(port);
  const auto png = client.get("/frame.png");
  ASSERT_EQ(png.status, 200u) << png.error;
  std::ofstream(dir / "daemon.png", std::ios::binary) << png.body;
  const io::RgbaImage served = screenshot(dir, "daemon.png");
  const auto through_jpeg = testing::difference(served, b, 48);
  if (through_jpeg.mean > 3.0) testing::save_comparison("viewer-remote", b, served);
  EXPECT_LT(through_jpeg.mean, 3.0) << "max " << through_jpeg.max;
  EXPECT_LT(through_jpeg.fraction_above, 0.01);
  RecordProperty("through_jpeg_mean", std::to_string(through_jpeg.mean));
  RecordProperty("through_jpeg_max", through_jpeg.max);
  EXPECT_GT(bright_extent(a).pixels, kWidth * kHeight / 50);
  EXPECT_GT(testing::difference(a, b, 24).fraction_above, 0.02) << "the drag changed nothing";

  // The drag's orbit reached the daemon and changed no setting: the budget degraded the frames
  // while the view moved, and the still view's frame is exact (what wait_settled waits for).
  const auto reply = client.get("/status");
  ASSERT_EQ(reply.status, 200u);
  const auto daemon_status = nlohmann::json::parse(reply.body);
  EXPECT_EQ(daemon_status["controls"]["camera"], "explicit");
  EXPECT_GE(daemon_status["control"]["accepted"].get<int>(), 1) << daemon_status.dump(2);
  EXPECT_EQ(daemon_status["controls"]["render.planes"], nullptr);  // "auto", as configured
  EXPECT_EQ(daemon_status["frames"]["quality"]["exact"], true) << daemon_status.dump(2);
  daemon.signal(SIGTERM);
  EXPECT_EQ(daemon.wait(30s), 0) << daemon.output();
}

TEST(ViewerWindow, ThePanelStaysLeftOfThePictureCentreWithALongSourceName) {
  // A recording in a long-named folder: unbounded, the panel grew as wide as the source's
  // name (about 800 px of text here). Its title bar, in ImGui's title colours, spans its
  // width; nothing else on a white background has those colours.
  ECHOSLICE_REQUIRE_SHARED_DATA("sonar/kmall/em2040-tampa-bay.kmall");
  testing::TempDir dir;
  const auto folder =
      dir / "a-survey-folder-with-a-very-long-name-from-the-acquisition-computer-2026-12-18";
  std::filesystem::create_directories(folder);
  for (const char* file : {"em2040-tampa-bay.kmall", "em2040-tampa-bay.kmwcd"}) {
    std::filesystem::create_symlink(testing::shared_data_dir() / "sonar/kmall" / file,
                                    folder / file);
  }
  const auto script = dir / "script.txt";
  std::ofstream(script) << "wait_scans 6\nwait_settled\nscreenshot p.png\nquit\n";
  constexpr int kWide = 640, kHigh = 360;
  ChildProcess viewer(
      {ECHOSLICE_VIEW_PATH, "--width", std::to_string(kWide), "--height", std::to_string(kHigh),
       "--set", "render.width=" + std::to_string(kWide), "--set",
       "render.height=" + std::to_string(kHigh), "--set", "render.background=[1, 1, 1]",
       "--screenshots", dir.path().string(), "--source",
       R"({type = "replay", path = ")" + (folder / "em2040-tampa-bay.kmall").string() + R"("})",
       "--script", script.string()},
      dir / "log.txt");
  const auto status = viewer.wait(120s);
  ASSERT_TRUE(status) << viewer.output();
  ASSERT_EQ(*status, 0) << viewer.output();
  auto image = io::read_image(dir / "p.png");
  ASSERT_TRUE(image) << image.error().message;
  // ImGui's dark style: TitleBg (10, 10, 10), TitleBgActive (41, 74, 122).
  const auto title_coloured = [](const std::uint8_t* p) {
    const auto near = [&](int r, int g, int b) {
      return std::abs(p[0] - r) <= 6 && std::abs(p[1] - g) <= 6 && std::abs(p[2] - b) <= 6;
    };
    return near(10, 10, 10) || near(41, 74, 122);
  };
  int right = -1;
  for (std::uint32_t y = 8; y < 30; ++y) {
    for (std::uint32_t x = 0; x < image.value().width; ++x) {
      if (title_coloured(image.value().at(x, y))) right = std::max(right, static_cast<int>(x));
    }
  }
  RecordProperty("panel_right_px", right);
  EXPECT_GT(right, 100) << "no panel title bar in the top left";
  EXPECT_LT(right, kWide / 2) << "the panel reaches the picture's centre";
  EXPECT_LE(right, 8 + static_cast<int>(0.38 * kWide) + 1);
}

TEST(ViewerWindow, RecordingsFillTheWindowByDefault) {
  // Issue 22's criteria on a viewer screenshot (as EchoslicedDefaultView on /frame.png):
  // each real recording replayed in the viewer, its own defaults (outlines on for sonar),
  // the panel hidden so the picture is measured, the colour scale left out of the extent.
  ECHOSLICE_REQUIRE_SHARED_DATA("sonar/kmall/em2040-tampa-bay.kmall");
  for (const testing::SharedRecording& r : testing::kSharedRecordings) {
    testing::TempDir dir;
    std::string source = R"({type = "replay", speed = 20, path = ")" +
                         (testing::shared_data_dir() / r.path).string() + "\"";
    if (*r.calibration) {
      source +=
          R"(, calibration = ")" + (testing::shared_data_dir() / r.calibration).string() + "\"";
    }
    source += "}";
    const auto script = dir / "script.txt";
    std::ofstream(script) << "wait_scans " << r.scans << "\nwait_settled\nscreenshot v.png\nquit\n";
    ChildProcess viewer(
        {ECHOSLICE_VIEW_PATH, "--no-panel", "--width", "384", "--height", "204", "--set",
         "render.width=384", "--set", "render.height=204", "--set", "render.colour_scale=false",
         "--screenshots", dir.path().string(), "--source", source, "--script", script.string()},
        dir / "log.txt");
    const auto status = viewer.wait(120s);
    ASSERT_TRUE(status) << r.name << ": " << viewer.output();
    ASSERT_EQ(*status, 0) << viewer.output();
    auto image = io::read_image(dir / "v.png");
    ASSERT_TRUE(image) << image.error().message;
    const testing::ViewMeasures m = testing::measure_view(image.value());
    const std::string where =
        std::string(r.name) + " in the viewer (" + (dir / "v.png").string() + ")";
    testing::expect_default_view(m, r.kind, where);
  }
}

TEST(ViewerWindow, ABadScriptIsAStartUpErrorNamingItsLine) {
  testing::TempDir dir;
  const auto script = dir / "script.txt";
  std::ofstream(script) << "wait_frames 1\nspin 3\n";
  ChildProcess viewer(viewer_args(dir, script), dir / "log.txt");
  const auto status = viewer.wait(60s);
  ASSERT_TRUE(status);
  EXPECT_EQ(*status, 2);
  EXPECT_THAT(viewer.output(), ::testing::HasSubstr("script.txt:2: spin: unknown"));
}

}  // namespace
}  // namespace echoslice
