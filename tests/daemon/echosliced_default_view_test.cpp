// What a new user of the daemon sees (issue 22's criteria, as DefaultView measures them for
// `echoslice render`): echosliced replaying each real recording in ../shared/data with
// default options at 384 × 204, its /frame.png once every scan is in a frame. A Kongsberg
// file's few pings face-on, the seabed across the view; the ultrasound sweeps volumetric.

#include <signal.h>

#include <fstream>
#include <string>
#include <string_view>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "clients/http_client.hpp"
#include "fixtures/recordings.hpp"
#include "fixtures/shared_data.hpp"
#include "fixtures/temp_dir.hpp"
#include "process/child_process.hpp"
#include "process/daemon_http_port.hpp"
#include "process/echosliced_status.hpp"
#include "reference/view_measures.hpp"

namespace echoslice {
namespace {

using namespace std::chrono_literals;
using nlohmann::json;

TEST(EchoslicedDefaultView, RecordingsReplayedFillTheViewBrightly) {
  ECHOSLICE_REQUIRE_SHARED_DATA("sonar/kmall/em2040-tampa-bay.kmall");
  for (const testing::SharedRecording& r : testing::kSharedRecordings) {
    testing::TempDir dir;  // kept on failure, with frame.png
    std::string source = fmt::format(R"({{type = "replay", path = "{}", speed = 20)",
                                     (testing::shared_data_dir() / r.path).string());
    if (*r.calibration) {
      source += fmt::format(R"(, calibration = "{}")",
                            (testing::shared_data_dir() / r.calibration).string());
    }
    source += "}";
    testing::ChildProcess daemon(
        {ECHOSLICED_PATH, "--source", source, "--set", "render.width=384", "--set",
         "render.height=204", "--set", "render.colour_scale=false", "--set",
         "daemon.status_interval_s=0.1", "--set", "output.frame_file=", "--set",
         "output.status_file=" + (dir / "status.json").string(), "--set",
         "http.listen=127.0.0.1:0"},
        dir / "log.txt");
    const std::uint16_t port = testing::http_port(dir, daemon);
    ASSERT_NE(port, 0) << daemon.output();
    // Every scan stored and in a frame (its own or a later one), the replay over.
    const auto done = testing::status_when(dir, daemon, [](const json& s) {
      const auto stored = s["store"]["stored"].get<std::uint64_t>();
      return stored > 0 && !s["sources"][0]["running"].get<bool>() &&
             stored == s["sources"][0]["accepted"].get<std::uint64_t>() &&
             s["frames"]["rendered"].get<std::uint64_t>() +
                     s["frames"]["scans_without_own_frame"].get<std::uint64_t>() ==
                 stored;
    });
    ASSERT_TRUE(done) << r.name << ": " << daemon.output();
    testing::HttpClient client(port);
    const auto png = client.get("/frame.png");
    ASSERT_EQ(png.status, 200u) << png.error;
    std::ofstream(dir / "frame.png", std::ios::binary) << png.body;
    const auto image = io::read_image(dir / "frame.png");
    ASSERT_TRUE(image.ok()) << image.error().message;
    const testing::ViewMeasures m = testing::measure_view(image.value());
    const std::string where = fmt::format("{} through /frame.png ({})", r.name,
                                          (dir / "frame.png").string());
    testing::expect_default_view(m, r.kind, where);
    // The spine's saturated first 141–176 rows of 0.079 mm are left out (near_field_test.cpp
    // measured them apart from the code); nothing of the others.
    const double near_field_m = (*done)["view"]["near_field_m"].get<double>();
    if (std::string_view(r.name) == "spine") {
      EXPECT_GE(near_field_m, 0.011);
      EXPECT_LE(near_field_m, 0.0142);
    } else {
      EXPECT_EQ(near_field_m, 0.0) << r.name;
    }
    daemon.signal(SIGTERM);
    EXPECT_EQ(daemon.wait(30s), 0) << daemon.output();
  }
}

}  // namespace
}  // namespace echoslice
