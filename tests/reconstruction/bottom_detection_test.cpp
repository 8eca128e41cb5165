// The bottom detector (reconstruction/bottom_detection.hpp): on beams written here, where the
// centroid and the top follow from the levels by hand; against the Kongsberg sounders' own
// detections; against the synthetic surveys' analytic sea bottom.

#include "echoslice/reconstruction/bottom_detection.hpp"

#include <cmath>
#include <cstdio>
#include <cstring>
#include <optional>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <glm/mat4x4.hpp>

#include "echoslice/io/recordings/kmall_reader.hpp"
#include "echoslice/io/synthetic/synthetic_survey.hpp"
#include "fixtures/shared_data.hpp"

namespace echoslice::reconstruction {
namespace {

constexpr double kDbAtZero = -100.0;
constexpr double kDbAtOne = 0.0;

// A fan of `beams` beams, 0.1 m per row from range 0, f32 levels in dB on a 100 dB scale.
io::Scan fan_scan(std::uint32_t beams, std::uint32_t rows, double water_db) {
  io::Scan scan;
  scan.width = beams;
  scan.height = rows;
  scan.pixel_format = io::PixelFormat::F32;
  io::FanGeometry fan;
  fan.angle_start_deg = -30.0;
  fan.angle_stop_deg = 30.0;
  fan.range_start_m = 0.0;
  fan.range_stop_m = 0.1 * rows;
  scan.geometry = fan;
  scan.metadata = {io::Modality::Sonar, io::DbScale{io::DbQuantity::Sv, kDbAtZero, kDbAtOne}};
  scan.pixels.resize(std::size_t{beams} * rows * sizeof(float));
  for (std::uint32_t v = 0; v < rows; ++v) {
    for (std::uint32_t u = 0; u < beams; ++u) {
      const float value = static_cast<float>((water_db - kDbAtZero) / (kDbAtOne - kDbAtZero));
      std::memcpy(scan.pixels.data() + (std::size_t{v} * beams + u) * sizeof(float), &value, 4);
    }
  }
  return scan;
}

void set_db(io::Scan& scan, std::uint32_t u, std::uint32_t v, double db) {
  const float value = static_cast<float>((db - kDbAtZero) / (kDbAtOne - kDbAtZero));
  std::memcpy(scan.pixels.data() + (std::size_t{v} * scan.width + u) * sizeof(float), &value, 4);
}

// A seabed echo from row 120 of beam 1: −20, −17, −20 dB over rows 120–122 on −80 dB water.
// Smoothed over 7 rows the peak is row 121; the rows within 15 dB of it (smoothed) are
// 119–123, whose raw powers are water except the three; the centroid of powers 10^−2, 10^−1.7,
// 10^−2 (and four of 10^−8) lies at row 121's centre, 121.5 → 12.15 m. The top: going up from
// row 121, row 119 (−80 dB) is more than 15 dB below the smoothed peak, so the echo begins at
// row 120's upper edge, 12.0 m.
TEST(BottomDetection, TheEchosCentroidIsTheBottomAndItsFirstRowTheTop) {
  io::Scan scan = fan_scan(3, 200, -80.0);
  set_db(scan, 1, 120, -20.0);
  set_db(scan, 1, 121, -17.0);
  set_db(scan, 1, 122, -20.0);
  const std::vector<BottomEcho> echoes = detect_bottom(scan, scan.valid_rect());
  ASSERT_EQ(echoes.size(), 3u);
  const double smoothed_peak = (-20.0 - 17.0 - 20.0 - 4 * 80.0) / 7.0;
  ASSERT_LT(-80.0, smoothed_peak - 15.0) << "the water rows beside it join the echo window";
  EXPECT_NEAR(echoes[1].range_m, 12.15, 1e-4);
  EXPECT_NEAR(echoes[1].top_range_m, 12.0, 1e-4);
  // Flat water: nothing stands 10 dB above the median.
  EXPECT_TRUE(std::isnan(echoes[0].range_m));
  EXPECT_TRUE(std::isnan(echoes[0].top_range_m));
  EXPECT_TRUE(std::isnan(echoes[2].range_m));
}

// The peak must stand margin_db above the beam's median, and lie beyond min_range_m.
TEST(BottomDetection, WeakEchoesAndTheRingingNearTheTransducerAreNoBottom) {
  io::Scan scan = fan_scan(2, 200, -80.0);
  for (std::uint32_t v = 100; v < 110; ++v) set_db(scan, 0, v, -73.0);  // 7 dB up: too weak
  for (std::uint32_t v = 0; v < 8; ++v) set_db(scan, 1, v, -10.0);      // within 1 m: ringing
  for (std::uint32_t v = 150; v < 160; ++v) set_db(scan, 1, v, -30.0);
  const std::vector<BottomEcho> echoes = detect_bottom(scan, scan.valid_rect());
  EXPECT_TRUE(std::isnan(echoes[0].range_m));
  EXPECT_NEAR(echoes[1].top_range_m, 15.0, 1e-4);
  EXPECT_NEAR(echoes[1].range_m, 15.5, 1e-4);  // ten equal rows: their middle
  BottomDetection stronger;
  stronger.margin_db = 60.0;
  EXPECT_TRUE(std::isnan(detect_bottom(scan, scan.valid_rect(), stronger)[1].range_m));
}

// The seabed is the swath's strongest echo: a beam whose echo is more than 15 dB weaker than
// most picks' (a school in a beam that does not reach the bottom) has none.
TEST(BottomDetection, AnEchoFarWeakerThanTheSwathsBottomIsNone) {
  io::Scan scan = fan_scan(5, 200, -80.0);
  for (std::uint32_t u = 0; u < 4; ++u) {
    for (std::uint32_t v = 150; v < 160; ++v) set_db(scan, u, v, -15.0);
  }
  for (std::uint32_t v = 60; v < 80; ++v) set_db(scan, 4, v, -35.0);  // 20 dB weaker
  std::vector<BottomEcho> echoes = detect_bottom(scan, scan.valid_rect());
  for (std::uint32_t u = 0; u < 4; ++u) EXPECT_NEAR(echoes[u].range_m, 15.5, 1e-4) << u;
  EXPECT_TRUE(std::isnan(echoes[4].range_m));
  for (std::uint32_t v = 60; v < 80; ++v) set_db(scan, 4, v, -25.0);  // 10 dB weaker: kept
  echoes = detect_bottom(scan, scan.valid_rect());
  EXPECT_NEAR(echoes[4].range_m, 7.0, 1e-4);
}

// The sounder's picks are kept; the tops are found around them; beams outside the valid
// extent have none.
TEST(BottomDetection, TheSoundersPicksAreKeptAndTheirTopsFound) {
  io::Scan scan = fan_scan(3, 200, -80.0);
  for (std::uint32_t u = 0; u < 3; ++u) {
    for (std::uint32_t v = 130; v < 134; ++v) set_db(scan, u, v, -20.0);
  }
  const float nan = std::numeric_limits<float>::quiet_NaN();
  scan.bottom_range_m = {13.21f, nan, 13.2f};
  const io::PixelRect valid{0, 0, 2, 200};
  const std::vector<BottomEcho> echoes = bottom_echoes(scan, valid);
  EXPECT_FLOAT_EQ(echoes[0].range_m, 13.21f);
  EXPECT_NEAR(echoes[0].top_range_m, 13.0, 1e-4);
  EXPECT_TRUE(std::isnan(echoes[1].range_m));
  EXPECT_TRUE(std::isnan(echoes[1].top_range_m));
  EXPECT_TRUE(std::isnan(echoes[2].range_m)) << "column 2 is outside the valid extent";
  // detect_bottom ignores them.
  EXPECT_NEAR(detect_bottom(scan, valid)[1].range_m, 13.2, 1e-4);
}

// Kongsberg files: echoslice's own bottom against the sounder's (its high-resolution
// detection, carried in bottom_range_m by the reader and checked against the datagrams in
// kmall_reader_test.cpp), on every beam where the sounder detected one: within 2 samples on
// ≥ 95 % of them (issue 23). Measured: EM2040 98.7 %, EM2042 95.2 %; the misses are the outer
// beams, where Kongsberg switches to phase detection, which the water column does not carry.
TEST(BottomDetection, WithinTwoSamplesOfTheKongsbergSoundersOwnOnMostBeams) {
  for (const std::string recording :
       {"sonar/kmall/em2040-tampa-bay", "sonar/kmall/em2042-ostend"}) {
    SCOPED_TRACE(recording);
    ECHOSLICE_REQUIRE_SHARED_DATA(recording + ".kmall");
    auto reader = io::KmallReader::open(testing::shared_data_dir() / (recording + ".kmall"));
    ASSERT_TRUE(reader.ok()) << reader.error().message;
    std::size_t beams = 0, within = 0, ours_only = 0;
    reader.value().read({}, [&](io::Scan&& scan) {
      const auto& fan = std::get<io::FanGeometry>(scan.geometry);
      const double sample_m = (fan.range_stop_m - fan.range_start_m) / scan.height;
      const std::vector<BottomEcho> ours = detect_bottom(scan, scan.valid_rect());
      for (std::uint32_t c = 0; c < scan.width; ++c) {
        const float theirs = scan.bottom_range_m[c];
        if (std::isnan(theirs)) {
          ours_only += !std::isnan(ours[c].range_m);
          continue;
        }
        ++beams;
        within += std::abs(ours[c].range_m - theirs) <= 2.0 * sample_m;
      }
    });
    ASSERT_GT(beams, 1000u);
    const double share = static_cast<double>(within) / static_cast<double>(beams);
    std::fprintf(stderr,
                 "%s: within 2 samples of the sounder's on %zu of %zu beams (%.1f %%); "
                 "a bottom on %zu beams where the sounder has none\n",
                 recording.c_str(), within, beams, 100.0 * share, ours_only);
    EXPECT_GE(share, 0.95);
  }
}

// The first range along a beam where the synthetic scene is seabed (or below), by marching
// in 0.1 m steps and halving the last; none within the fan's range.
std::optional<double> surface_range_m(const io::SyntheticSurvey& survey, const io::Scan& scan,
                                      std::uint32_t column) {
  const auto& fan = std::get<io::FanGeometry>(scan.geometry);
  const double phi = io::beam_angle_deg(fan, scan.width, column) * M_PI / 180.0;
  auto seabed = [&](double rho) {
    const glm::dvec4 world = scan.pose * glm::dvec4(rho * std::sin(phi), rho * std::cos(phi), 0, 1);
    const io::SyntheticRegion region = survey.region(glm::dvec3(world), scan.timestamp_s);
    return region == io::SyntheticRegion::Seabed || region == io::SyntheticRegion::SubBottom;
  };
  double above = fan.range_start_m;
  for (double rho = above + 0.1; rho <= fan.range_stop_m; rho += 0.1) {
    if (!seabed(rho)) {
      above = rho;
      continue;
    }
    double below = rho;
    while (below - above > 1e-3) {
      const double mid = 0.5 * (above + below);
      (seabed(mid) ? below : above) = mid;
    }
    return 0.5 * (above + below);
  }
  return std::nullopt;
}

// Synthetic surveys (seeds 1–3; straight, turn and zigzag tracks): the echo's top within
// 0.5 m of the analytic bottom surface along the beam on ≥ 95 % of the beams that reach it
// (issue 23; rows are 0.39 m, so a pick is within about a row). The synthetic seabed echo
// starts at the surface and fades over 5 m below it, so its centroid lies metres deep; the
// top is where the seabed begins. Beams that reach no bottom find none.
TEST(BottomDetection, TheEchosTopIsTheSyntheticSeaBottomOnMostBeams) {
  std::size_t beams = 0, within = 0, false_picks = 0, empty_beams = 0;
  for (const io::SyntheticTrack track :
       {io::SyntheticTrack::Straight, io::SyntheticTrack::Turn, io::SyntheticTrack::Zigzag}) {
    for (std::uint64_t seed = 1; seed <= 3; ++seed) {
      io::SyntheticOptions options;
      options.pings = 12;
      options.track = track;
      options.seed = seed;
      const io::SyntheticSurvey survey(options);
      for (std::uint32_t i = 0; i < survey.size(); ++i) {
        const io::Scan scan = survey.scan(i);
        const std::vector<BottomEcho> ours = detect_bottom(scan, scan.valid_rect());
        for (std::uint32_t c = 0; c < scan.width; ++c) {
          const std::optional<double> truth = surface_range_m(survey, scan, c);
          if (!truth) {
            ++empty_beams;
            false_picks += !std::isnan(ours[c].top_range_m);
            continue;
          }
          ++beams;
          within += std::abs(ours[c].top_range_m - *truth) <= 0.5;
        }
      }
    }
  }
  const double share = static_cast<double>(within) / static_cast<double>(beams);
  std::fprintf(stderr,
               "synthetic: top within 0.5 m of the surface on %zu of %zu beams (%.1f %%); "
               "%zu picks on %zu beams that reach no bottom\n",
               within, beams, 100.0 * share, false_picks, empty_beams);
  ASSERT_GT(beams, 3000u);
  EXPECT_GE(share, 0.95);
  EXPECT_LE(false_picks, empty_beams / 20);
}

}  // namespace
}  // namespace echoslice::reconstruction
