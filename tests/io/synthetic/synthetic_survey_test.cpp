// Synthetic surveys: deterministic for a seed, realistic in the ways the issue names, and
// faithful to their own ground truth.

#include <cmath>
#include <numbers>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <glm/geometric.hpp>

#include "echoslice/io/core/scan_validator.hpp"
#include "echoslice/io/survey/survey_summary.hpp"
#include "echoslice/io/survey/survey_writer.hpp"
#include "echoslice/io/synthetic/synthetic_survey.hpp"
#include "fixtures/temp_dir.hpp"

namespace echoslice::io {
namespace {

using echoslice::testing::read_file;
using echoslice::testing::TempDir;

SyntheticOptions options(SyntheticKind kind, std::uint32_t pings, std::uint64_t seed,
                         SyntheticTrack track = SyntheticTrack::Straight) {
  SyntheticOptions o;
  o.kind = kind;
  o.pings = pings;
  o.seed = seed;
  o.track = track;
  return o;
}

void write_synthetic(const std::filesystem::path& dir, const SyntheticOptions& o) {
  const SyntheticSurvey survey(o);
  auto writer = SurveyWriter::create(dir, survey.manifest());
  ASSERT_TRUE(writer.ok()) << writer.error().message;
  for (std::uint32_t i = 0; i < survey.size(); ++i) ASSERT_TRUE(writer->write(survey.scan(i)).ok());
  echoslice::testing::write_file(dir / "ground_truth.toml", survey.ground_truth_toml());
}

// Every file of `a` has a byte-identical twin in `b` and vice versa.
bool same_bytes(const std::filesystem::path& a, const std::filesystem::path& b) {
  std::size_t files = 0;
  for (const auto& entry : std::filesystem::recursive_directory_iterator(a)) {
    if (!entry.is_regular_file()) continue;
    ++files;
    const auto twin = b / std::filesystem::relative(entry.path(), a);
    if (!std::filesystem::exists(twin) || read_file(entry.path()) != read_file(twin)) return false;
  }
  std::size_t twins = 0;
  for (const auto& entry : std::filesystem::recursive_directory_iterator(b)) {
    twins += entry.is_regular_file() ? 1 : 0;
  }
  return files == twins && files > 0;
}

TEST(SyntheticSurvey, SameSeedSameBytesDifferentSeedDifferentBytes) {
  for (SyntheticKind kind : {SyntheticKind::Sonar, SyntheticKind::Ultrasound}) {
    TempDir dir;
    write_synthetic(dir / "a", options(kind, 6, 42));
    write_synthetic(dir / "b", options(kind, 6, 42));
    write_synthetic(dir / "c", options(kind, 6, 43));
    EXPECT_TRUE(same_bytes(dir / "a", dir / "b")) << to_string(kind);
    EXPECT_NE(read_file(dir / "a/scans/000003.png"), read_file(dir / "c/scans/000003.png"));
    EXPECT_NE(read_file(dir / "a/ground_truth.toml"), read_file(dir / "c/ground_truth.toml"));
  }
}

TEST(SyntheticSurvey, ScanDoesNotDependOnTheOrderScansAreMadeIn) {
  const SyntheticSurvey first(options(SyntheticKind::Sonar, 10, 5, SyntheticTrack::Zigzag));
  const Scan direct = first.scan(7);
  const SyntheticSurvey second(options(SyntheticKind::Sonar, 10, 5, SyntheticTrack::Zigzag));
  for (std::uint32_t i = 0; i < 7; ++i) (void)second.scan(i);
  const Scan after = second.scan(7);
  EXPECT_EQ(direct.pixels, after.pixels);
  EXPECT_EQ(direct.timestamp_s, after.timestamp_s);
  EXPECT_EQ(direct.pose, after.pose);
}

TEST(SyntheticSurvey, SonarIsAnMe70LikeFanFromAMovingRollingVessel) {
  const SyntheticSurvey survey(options(SyntheticKind::Sonar, 40, 3));
  SurveySummary summary;
  double min_origin_z = 1e9, max_origin_z = -1e9, max_tilt = 0.0;
  for (std::uint32_t i = 0; i < survey.size(); ++i) {
    const Scan scan = survey.scan(i);
    EXPECT_TRUE(validate_scan(scan).empty());
    summary.add(scan);
    min_origin_z = std::min(min_origin_z, scan.pose[3].z);
    max_origin_z = std::max(max_origin_z, scan.pose[3].z);
    // The plane's x axis (starboard) leaves the horizontal when the vessel rolls.
    max_tilt = std::max(max_tilt, std::abs(scan.pose[0].z));
  }
  const Scan first = survey.scan(0);
  ASSERT_TRUE(std::holds_alternative<FanGeometry>(first.geometry));
  const auto& fan = std::get<FanGeometry>(first.geometry);
  EXPECT_EQ(first.width, 45u);
  EXPECT_EQ(fan.angle_start_deg, -70.0);
  EXPECT_EQ(fan.angle_stop_deg, 70.0);
  EXPECT_EQ(fan.range_start_m, 0.0);
  EXPECT_EQ(fan.range_stop_m, 100.0);
  EXPECT_GE(summary.mean_rate_hz(), 1.0);
  EXPECT_LE(summary.mean_rate_hz(), 2.0);
  EXPECT_GE(summary.mean_speed_m_s(), 2.0);
  EXPECT_LE(summary.mean_speed_m_s(), 5.0);
  EXPECT_GT(max_origin_z - min_origin_z, 0.05);                   // heave
  EXPECT_GT(max_tilt, std::sin(1.0 * std::numbers::pi / 180.0));  // roll beyond 1°
  // The fan looks down: the central beam's far end is ~100 m below the transducer.
  const glm::dvec3 down = -glm::dvec3(first.pose[1]);
  EXPECT_GT(down.z, 0.99);
}

TEST(SyntheticSurvey, StabilisedFansStayVerticalAndAthwartships) {
  SyntheticOptions o = options(SyntheticKind::Sonar, 20, 3);
  o.stabilised = true;
  const SyntheticSurvey survey(o);
  for (std::uint32_t i = 0; i < survey.size(); ++i) {
    const Scan scan = survey.scan(i);
    EXPECT_NEAR(scan.pose[0].z, 0.0, 1e-12);   // starboard stays horizontal: no roll
    EXPECT_NEAR(scan.pose[1].z, -1.0, 1e-12);  // the central beam points straight down
  }
  o.stabilised = false;
  EXPECT_GT(std::abs(SyntheticSurvey(o).scan(5).pose[0].z), 1e-3);
}

TEST(SyntheticSurvey, UltrasoundIsAFreehandSweepOfCartesianFrames) {
  const SyntheticSurvey survey(options(SyntheticKind::Ultrasound, 30, 3));
  SurveySummary summary;
  for (std::uint32_t i = 0; i < survey.size(); ++i) {
    const Scan scan = survey.scan(i);
    EXPECT_TRUE(validate_scan(scan).empty());
    EXPECT_TRUE(std::holds_alternative<CartesianGeometry>(scan.geometry));
    summary.add(scan);
  }
  EXPECT_GE(summary.mean_rate_hz(), 20.0);
  EXPECT_LE(summary.mean_rate_hz(), 60.0);
  EXPECT_GT(summary.mean_speed_m_s(), 5e-3);  // metres per second: a hand's sweep
  EXPECT_LT(summary.mean_speed_m_s(), 30e-3);
}

// Heading of the plane normal (sonar: forward) in radians, compass convention.
double heading_of(const Scan& scan) { return std::atan2(scan.pose[2].x, scan.pose[2].y); }

TEST(SyntheticSurvey, TracksTurnAndLoopAsNamed) {
  const SyntheticSurvey turn(options(SyntheticKind::Sonar, 50, 9, SyntheticTrack::Turn));
  double turned = heading_of(turn.scan(49)) - heading_of(turn.scan(0));
  turned = std::remainder(turned, 2 * std::numbers::pi);
  EXPECT_NEAR(std::abs(turned), std::numbers::pi / 2, 0.1);  // pitch perturbs the normal a little

  const SyntheticSurvey loop(options(SyntheticKind::Sonar, 60, 9, SyntheticTrack::Loop));
  SurveySummary summary;
  for (std::uint32_t i = 0; i < loop.size(); ++i) summary.add(loop.scan(i));
  const double closing =
      glm::distance(glm::dvec2(loop.scan(0).pose[3]), glm::dvec2(loop.scan(59).pose[3]));
  EXPECT_LT(closing, 0.1 * summary.track_length_m());  // back near the start

  const SyntheticSurvey zigzag(options(SyntheticKind::Sonar, 64, 9, SyntheticTrack::Zigzag));
  double lo = 1e9, hi = -1e9;
  const double h0 = heading_of(zigzag.scan(0));
  for (std::uint32_t i = 0; i < zigzag.size(); ++i) {
    const double d = std::remainder(heading_of(zigzag.scan(i)) - h0, 2 * std::numbers::pi);
    lo = std::min(lo, d);
    hi = std::max(hi, d);
  }
  EXPECT_GT(hi - lo, 0.8);  // legs about 70° apart
}

// Mean intensity of the pixels whose ground-truth density is above 0.5, minus that of the
// pixels whose density is below `dark_below`: the scans must show what the ground truth holds.
void expect_scans_show_ground_truth(const SyntheticSurvey& survey, double dark_below,
                                    double margin) {
  double bright_sum = 0.0, dark_sum = 0.0;
  std::size_t bright = 0, dark = 0;
  for (std::uint32_t i = 0; i < survey.size(); ++i) {
    const Scan scan = survey.scan(i);
    for (std::uint32_t v = 0; v < scan.height; ++v) {
      for (std::uint32_t u = 0; u < scan.width; ++u) {
        const glm::dvec2 q = pixel_centre_on_plane(scan.geometry, scan.width, scan.height, u, v);
        const glm::dvec3 p(scan.pose * glm::dvec4(q, 0.0, 1.0));
        const double d = survey.density(p, scan.timestamp_s);
        if (d > 0.5) {
          bright_sum += static_cast<double>(scan.intensity(u, v));
          ++bright;
        } else if (d < dark_below) {
          dark_sum += static_cast<double>(scan.intensity(u, v));
          ++dark;
        }
      }
    }
  }
  ASSERT_GT(bright, 20u);
  ASSERT_GT(dark, 20u);
  EXPECT_GT(bright_sum / static_cast<double>(bright) - dark_sum / static_cast<double>(dark),
            margin);
}

TEST(SyntheticSurvey, SonarScansShowSchoolsAndBottomOfTheGroundTruth) {
  // Empty water (density < 0.02) against schools and bottom (> 0.5).
  expect_scans_show_ground_truth(SyntheticSurvey(options(SyntheticKind::Sonar, 64, 1)), 0.02, 0.4);
  EXPECT_THAT(SyntheticSurvey(options(SyntheticKind::Sonar, 4, 1)).ground_truth_toml(),
              ::testing::HasSubstr("[[school]]"));
}

TEST(SyntheticSurvey, UltrasoundScansShowThePhantomOfTheGroundTruth) {
  // Background gel (0.1) and anechoic regions against the bright sphere, wall and wires.
  expect_scans_show_ground_truth(SyntheticSurvey(options(SyntheticKind::Ultrasound, 32, 1)), 0.15,
                                 0.2);
}

TEST(SyntheticSurvey, PixelFormatsQuantiseTheSameIntensities) {
  SyntheticOptions o = options(SyntheticKind::Sonar, 2, 11);
  const Scan u8 = SyntheticSurvey(o).scan(1);
  o.pixel_format = PixelFormat::U16;
  const Scan u16 = SyntheticSurvey(o).scan(1);
  o.pixel_format = PixelFormat::F32;
  const Scan f32 = SyntheticSurvey(o).scan(1);
  EXPECT_EQ(f32.pixels.size(), 4 * u8.pixels.size());
  for (std::uint32_t v = 0; v < u8.height; v += 7) {
    for (std::uint32_t u = 0; u < u8.width; u += 3) {
      EXPECT_NEAR(u8.intensity(u, v), f32.intensity(u, v), 0.5 / 255 + 1e-6);
      EXPECT_NEAR(u16.intensity(u, v), f32.intensity(u, v), 0.5 / 65535 + 1e-6);
    }
  }
}

}  // namespace
}  // namespace echoslice::io
