// Synthetic surveys: deterministic for a seed, realistic in the ways the issue names, and
// faithful to their own ground truth.

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>
#include <optional>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <toml++/toml.h>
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

// Every pixel of every scan of the survey: f(scan, u, v, its centre on the plane, in world).
template <class F>
void for_each_pixel(const SyntheticSurvey& survey, F&& f) {
  for (std::uint32_t i = 0; i < survey.size(); ++i) {
    const Scan scan = survey.scan(i);
    for (std::uint32_t v = 0; v < scan.height; ++v) {
      for (std::uint32_t u = 0; u < scan.width; ++u) {
        const glm::dvec2 q = pixel_centre_on_plane(scan.geometry, scan.width, scan.height, u, v);
        f(scan, u, v, q, glm::dvec3(scan.pose * glm::dvec4(q, 0.0, 1.0)));
      }
    }
  }
}

// Mean intensity of the pixels whose ground-truth density is above 0.5, minus that of the
// pixels whose density is below `dark_below`: the scans must show what the ground truth holds.
void expect_scans_show_ground_truth(const SyntheticSurvey& survey, double dark_below,
                                    double margin) {
  double bright_sum = 0.0, dark_sum = 0.0;
  std::size_t bright = 0, dark = 0;
  for_each_pixel(survey, [&](const Scan& scan, std::uint32_t u, std::uint32_t v,
                             const glm::dvec2&, const glm::dvec3& p) {
    const double d = survey.density(p, scan.timestamp_s);
    if (d > 0.5) {
      bright_sum += static_cast<double>(scan.intensity(u, v));
      ++bright;
    } else if (d < dark_below) {
      dark_sum += static_cast<double>(scan.intensity(u, v));
      ++dark;
    }
  });
  ASSERT_GT(bright, 20u);
  ASSERT_GT(dark, 20u);
  EXPECT_GT(bright_sum / static_cast<double>(bright) - dark_sum / static_cast<double>(dark),
            margin);
}

TEST(SyntheticSurvey, SonarScansShowSchoolsAndBottomOfTheGroundTruth) {
  // Empty water (density < 0.02: Sv below −88 dB, noise only) against school cores and the
  // bottom (> 0.5: Sv above −45 dB).
  expect_scans_show_ground_truth(SyntheticSurvey(options(SyntheticKind::Sonar, 64, 1)), 0.02, 0.4);
  EXPECT_THAT(SyntheticSurvey(options(SyntheticKind::Sonar, 4, 1)).ground_truth_toml(),
              ::testing::HasSubstr("[[school]]"));
}

TEST(SyntheticSurvey, UltrasoundScansShowThePhantomOfTheGroundTruth) {
  // Anechoic cyst and lumen (density 0) against the specular surfaces and wires (> 0.5).
  expect_scans_show_ground_truth(SyntheticSurvey(options(SyntheticKind::Ultrasound, 32, 1)), 0.05,
                                 0.6);
}

// What the pixels of a survey's scans show, sorted by their ground-truth region.
struct Pixel {
  double intensity;
  double density;
  double range_m;  // from the plane's origin (the transducer or the probe face)
  double depth_m;  // world −z
};

std::map<SyntheticRegion, std::vector<Pixel>> pixels_by_region(const SyntheticSurvey& survey) {
  std::map<SyntheticRegion, std::vector<Pixel>> out;
  for_each_pixel(survey, [&](const Scan& scan, std::uint32_t u, std::uint32_t v,
                             const glm::dvec2& q, const glm::dvec3& p) {
    out[survey.region(p, scan.timestamp_s)].push_back(
        {static_cast<double>(scan.intensity(u, v)), survey.density(p, scan.timestamp_s),
         glm::length(q), -p.z});
  });
  return out;
}

double quantile(std::vector<double> values, double q) {
  EXPECT_FALSE(values.empty());
  if (values.empty()) return std::nan("");
  const auto k = static_cast<std::size_t>(q * static_cast<double>(values.size() - 1));
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(k), values.end());
  return values[k];
}

template <typename F>
std::vector<double> map_pixels(const std::vector<Pixel>& pixels, F f) {
  std::vector<double> out;
  for (const Pixel& p : pixels) {
    if (const auto value = f(p)) out.push_back(*value);
  }
  return out;
}

// docs/formats.md (ground_truth.toml): synthetic sonar intensities are Sv, −90 dB at 0 and
// 0 dB at 1, linear in between.
double sonar_db(double intensity) { return -90.0 + 90.0 * intensity; }

TEST(SyntheticSurvey, SonarRangeConstantsAreTheDocumentedOnes) {
  EXPECT_EQ(kSyntheticSonarDbAtZero, -90.0);
  EXPECT_EQ(kSyntheticSonarDbAtOne, 0.0);
  EXPECT_EQ(kSyntheticUltrasoundDynamicRangeDb, 60.0);
}

TEST(SyntheticSurvey, SonarEchoesAreSvOfSchoolsSeabedAndNoiseAsEchogramsShowThem) {
  const auto regions = pixels_by_region(SyntheticSurvey(options(SyntheticKind::Sonar, 64, 1)));
  auto db_of = [](const Pixel& p) { return std::optional(sonar_db(p.intensity)); };
  const auto school = map_pixels(regions.at(SyntheticRegion::School), db_of);
  const auto seabed = map_pixels(regions.at(SyntheticRegion::Seabed), db_of);
  // Open water away from the transducer's ringing (first 10 m) and the plankton layer
  // (16 ± 3 m deep): noise alone.
  const auto noise = map_pixels(regions.at(SyntheticRegion::None), [](const Pixel& p) {
    return p.range_m > 10.0 && std::abs(p.depth_m - 16.0) > 12.0
               ? std::optional(sonar_db(p.intensity))
               : std::nullopt;
  });
  ASSERT_GT(school.size(), 500u);
  ASSERT_GT(seabed.size(), 500u);
  ASSERT_GT(noise.size(), 10000u);
  // Herring-like schools −55 to −30 dB; a sandy or muddy seabed −20 to −10 dB.
  EXPECT_GE(quantile(school, 0.5), -55.0);
  EXPECT_LE(quantile(school, 0.5), -30.0);
  EXPECT_GE(quantile(seabed, 0.5), -20.0);
  EXPECT_LE(quantile(seabed, 0.5), -10.0);
  // Noise about −75 dB (±2 dB: speckle of 4 looks shifts the median by −0.4 dB), varying
  // like speckle (a 4-look gamma's spread, 2.3 dB, within a factor of 2).
  EXPECT_NEAR(quantile(noise, 0.5), -75.0, 2.0);
  EXPECT_GT(quantile(noise, 0.84) - quantile(noise, 0.16), 2 * 1.15);
  EXPECT_LT(quantile(noise, 0.84) - quantile(noise, 0.16), 2 * 4.6);
  // One u8 step is 90/255 = 0.35 dB: noise stays above 0 and the seabed below 255.
  EXPECT_GT(quantile(noise, 0.001), -90.0 + 0.5);
  EXPECT_LT(quantile(seabed, 0.999), 0.0 - 0.5);
  // A transfer function can tell them apart: most school pixels below most seabed pixels,
  // and both well above the noise.
  EXPECT_LT(quantile(school, 0.9), quantile(seabed, 0.1));
  EXPECT_GT(quantile(school, 0.1), quantile(noise, 0.99));
}

TEST(SyntheticSurvey, SonarDensityIsTheSvOfSchoolsAndBottomBeforeSpeckleAndNoise) {
  const auto regions = pixels_by_region(SyntheticSurvey(options(SyntheticKind::Sonar, 32, 2)));
  for (SyntheticRegion region : {SyntheticRegion::School, SyntheticRegion::Seabed}) {
    // Pixel dB minus the density's dB: speckle only, whose median for the mean of 4
    // exponentials is 10·log10(0.918) = −0.37 dB (noise is 40 dB lower and adds nothing).
    const auto difference = map_pixels(regions.at(region), [](const Pixel& p) {
      return std::optional(sonar_db(p.intensity) - sonar_db(p.density));
    });
    EXPECT_NEAR(quantile(difference, 0.5), -0.37, 0.3) << to_string(region);
  }
  // Water holds no scene object: its density is 0.
  for (const Pixel& p : regions.at(SyntheticRegion::None)) ASSERT_EQ(p.density, 0.0);
}

TEST(SyntheticSurvey, SonarRegionsAreWhereTheGroundTruthFilePutsThem) {
  const SyntheticSurvey survey(options(SyntheticKind::Sonar, 16, 4));
  const toml::table truth = toml::parse(survey.ground_truth_toml());
  EXPECT_EQ(truth["quantity"].value<std::string>(), "Sv");
  EXPECT_EQ(truth["db_at_zero"].value<double>(), -90.0);
  EXPECT_EQ(truth["db_at_one"].value<double>(), 0.0);
  const double t0 = truth["start_time_s"].value<double>().value();
  const toml::array& schools = *truth["school"].as_array();
  ASSERT_FALSE(schools.empty());
  for (const auto& node : schools) {
    const toml::table& school = *node.as_table();
    auto vec3_at = [&](const char* key) {
      const toml::array& a = *school[key].as_array();
      return glm::dvec3(a[0].value<double>().value(), a[1].value<double>().value(),
                        a[2].value<double>().value());
    };
    const double t = t0 + 10.0;
    const glm::dvec3 centre = vec3_at("centre_m") + 10.0 * vec3_at("drift_m_per_s");
    EXPECT_EQ(survey.region(centre, t), SyntheticRegion::School);
    // Above the school by more than its half height: water.
    const glm::dvec3 above = centre + glm::dvec3(0.0, 0.0, vec3_at("semi_axes_m").z + 1.0);
    EXPECT_EQ(survey.region(above, t), SyntheticRegion::None);
  }
  // The bottom's depth at the origin, from the file's formula: x = 0 leaves sin(phase).
  const toml::table& bottom = *truth["bottom"].as_table();
  const double depth = bottom["base_depth_m"].value<double>().value() +
                       bottom["amplitude_m"].value<double>().value() *
                           std::sin(bottom["phase"].value<double>().value());
  const double layer = bottom["layer_m"].value<double>().value();
  EXPECT_EQ(survey.region({0.0, 0.0, -(depth - 0.5)}, t0), SyntheticRegion::None);
  EXPECT_EQ(survey.region({0.0, 0.0, -(depth + 0.5 * layer)}, t0), SyntheticRegion::Seabed);
  EXPECT_EQ(survey.region({0.0, 0.0, -(depth + layer + 1.0)}, t0), SyntheticRegion::SubBottom);
}

TEST(SyntheticSurvey, UltrasoundShowsBrightSpecularSurfacesOverSpeckle) {
  const auto regions = pixels_by_region(SyntheticSurvey(options(SyntheticKind::Ultrasound, 32, 1)));
  auto intensity = [](const Pixel& p) { return std::optional(p.intensity); };
  const auto tissue = map_pixels(regions.at(SyntheticRegion::Tissue), intensity);
  const auto surface = map_pixels(regions.at(SyntheticRegion::Interface), intensity);
  const auto anechoic = map_pixels(regions.at(SyntheticRegion::Anechoic), intensity);
  ASSERT_GT(surface.size(), 1000u);
  ASSERT_GT(anechoic.size(), 1000u);
  // Tissue speckle mostly 0.1–0.35 on the 60 dB display (Rayleigh: 8 dB from the 10th
  // percentile to the median, 5 dB from the median to the 90th; ±0.03 for the depth).
  EXPECT_GE(quantile(tissue, 0.1), 0.07);
  EXPECT_LE(quantile(tissue, 0.9), 0.38);
  EXPECT_NEAR(quantile(tissue, 0.5), 0.24, 0.04);
  // Specular surfaces and wires 0.8–1.0; anechoic insides dark.
  EXPECT_GE(quantile(surface, 0.1), 0.78);
  EXPECT_GE(quantile(surface, 0.5), 0.85);
  EXPECT_LE(quantile(surface, 0.5), 1.0);
  EXPECT_LT(quantile(anechoic, 0.9), 0.05);
  // The default ultrasound transfer function is transparent to 0.4: it shows the surfaces
  // and hides the speckle.
  EXPECT_LT(quantile(tissue, 0.95), 0.4);
  EXPECT_GT(quantile(surface, 0.02), 0.6);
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
