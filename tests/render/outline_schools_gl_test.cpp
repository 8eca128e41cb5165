// Outlines ring fish schools, not the sea bottom (issue 23): synthetic surveys rendered at the
// default view with outlines on, the rings (what outlines change in the frame) against the
// analytic schools' above-threshold parts inside the swath, projected with the frame's camera.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <glm/mat4x4.hpp>

#include "echoslice/io/core/rgba_image.hpp"
#include "echoslice/io/synthetic/synthetic_survey.hpp"
#include "echoslice/render/core/view_defaults.hpp"
#include "echoslice/render/volume_renderer.hpp"
#include "fixtures/headless_gl_test.hpp"
#include "reference/synthetic_schools.hpp"

namespace echoslice::render {
namespace {

class OutlineSchoolsGL : public testing::HeadlessGLTest {};

constexpr std::uint32_t kWidth = 384, kHeight = 204;
constexpr int kNear = 8;  // px: the "within 8 px"

// Pixels (row-major, y down as the image) whose colour the outlines changed by more than 48
// of 255 in a channel: the rings.
std::vector<std::uint8_t> ring_pixels(const io::RgbaImage& with, const io::RgbaImage& without) {
  std::vector<std::uint8_t> rings(std::size_t{kWidth} * kHeight, 0);
  for (std::size_t p = 0; p < rings.size(); ++p) {
    for (int c = 0; c < 3; ++c) {
      if (std::abs(int{with.pixels[4 * p + c]} - int{without.pixels[4 * p + c]}) > 48) rings[p] = 1;
    }
  }
  return rings;
}

// Within `radius` px of a set pixel (a square neighbourhood).
std::vector<std::uint8_t> dilated(const std::vector<std::uint8_t>& mask, int radius) {
  std::vector<std::uint8_t> rows(mask.size(), 0), out(mask.size(), 0);
  const int w = kWidth, h = kHeight;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      for (int d = -radius; d <= radius && !rows[y * w + x]; ++d) {
        const int xx = x + d;
        if (xx >= 0 && xx < w && mask[y * w + xx]) rows[y * w + x] = 1;
      }
    }
  }
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      for (int d = -radius; d <= radius && !out[y * w + x]; ++d) {
        const int yy = y + d;
        if (yy >= 0 && yy < h && rows[yy * w + x]) out[y * w + x] = 1;
      }
    }
  }
  return out;
}

// The two measures, default view (384×204, outlines on, the default threshold):
// ≥ 80 % of ring pixels lie within 8 px of a school's projected silhouette (none along the
// bottom), and each school in view has ≥ 50 % of its silhouette within 8 px of a ring pixel.
// Synthetic surveys, seeds 1–3, straight track. The silhouette: the analytic above-threshold
// points inside the swath (synthetic_schools.hpp) projected with the frame's camera.
TEST_F(OutlineSchoolsGL, RingsLieOnTheSchoolsAndNotOnTheBottom) {
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    SCOPED_TRACE(::testing::Message() << "seed " << seed);
    io::SyntheticOptions options;
    options.seed = seed;
    const io::SyntheticSurvey survey(options);
    VolumeRenderer renderer(survey.size(), std::nullopt, 1,
                            {reconstruction::NearField::Mode::Saturated},
                            {reconstruction::Seabed::Mode::Auto, 0.5, {}});
    std::vector<testing::StoredPing> pings;
    for (std::uint32_t i = 0; i < survey.size(); ++i) {
      io::Scan scan = survey.scan(i);
      ASSERT_TRUE(static_cast<bool>(renderer.insert(scan)));
      const reconstruction::StoredScan& stored = renderer.store().newest();
      pings.push_back({std::move(scan), stored.valid, stored.seabed_rows,
                       renderer.store().near_field().depth_in_force_m()});
    }
    RenderSettings settings;
    settings.width = kWidth;
    settings.height = kHeight;
    std::optional<IntensityWindow> window;
    ViewChoices choices;
    choices.outlines = true;
    apply_data_defaults(choices, 0.0, renderer.store(), window, settings);
    // The rings alone: the legend along the track (drawn with them) is no ring.
    settings.measures.legend = false;
    settings.outlines.enabled = false;
    const io::RgbaImage without = renderer.render(settings);
    settings.outlines.enabled = true;
    const io::RgbaImage with = renderer.render(settings);
    const std::vector<std::uint8_t> rings = ring_pixels(with, without);
    if (::testing::Test::HasFailure() || std::getenv("ECHOSLICE_KEEP_IMAGES")) {
      (void)io::write_image(std::filesystem::path(::testing::TempDir()) /
                                ("outline-schools-" + std::to_string(seed) + ".png"),
                            with);
    }

    // The schools' silhouettes, each on its own, in the frame's camera.
    const Camera camera = renderer.default_camera(settings);
    const glm::dmat4 to_clip =
        projection_matrix(camera, static_cast<double>(kWidth) / kHeight, 0.1, 1e4) *
        view_matrix(camera);
    double start_time_s = 0.0;
    std::vector<std::vector<std::uint8_t>> silhouettes;
    std::vector<std::uint8_t> any_school(rings.size(), 0);
    for (const testing::TruthSchool& school : testing::truth_schools(survey, start_time_s)) {
      const testing::TruthVolume truth =
          testing::truth_volume(survey, pings, school, start_time_s, settings.outlines.threshold);
      if (truth.volume_m3 < 50.0) continue;
      std::vector<std::uint8_t> mask(rings.size(), 0);
      for (const glm::dvec3& p : truth.points) {
        const glm::dvec4 clip = to_clip * glm::dvec4(p, 1.0);
        if (clip.w <= 0.0) continue;
        const double x = (clip.x / clip.w * 0.5 + 0.5) * kWidth;
        const double y = (0.5 - clip.y / clip.w * 0.5) * kHeight;  // image rows run down
        if (x < 0 || y < 0 || x >= kWidth || y >= kHeight) continue;
        mask[static_cast<std::size_t>(y) * kWidth + static_cast<std::size_t>(x)] = 1;
      }
      for (std::size_t k = 0; k < mask.size(); ++k) any_school[k] |= mask[k];
      silhouettes.push_back(std::move(mask));
    }
    ASSERT_FALSE(silhouettes.empty());
    const std::vector<std::uint8_t> near_school = dilated(any_school, kNear);
    std::size_t ring_count = 0, on_schools = 0;
    for (std::size_t k = 0; k < rings.size(); ++k) {
      ring_count += rings[k];
      on_schools += rings[k] && near_school[k];
    }
    const double precision =
        ring_count ? static_cast<double>(on_schools) / static_cast<double>(ring_count) : 0.0;
    const std::vector<std::uint8_t> near_ring = dilated(rings, kNear);
    std::fprintf(stderr, "seed %llu: %zu ring pixels, %.1f %% within 8 px of a school\n",
                 static_cast<unsigned long long>(seed), ring_count, 100.0 * precision);
    EXPECT_GT(ring_count, 50u);
    EXPECT_GE(precision, 0.8);
    for (const std::vector<std::uint8_t>& mask : silhouettes) {
      std::size_t pixels = 0, ringed = 0;
      for (std::size_t k = 0; k < mask.size(); ++k) {
        pixels += mask[k];
        ringed += mask[k] && near_ring[k];
      }
      const double recall =
          pixels ? static_cast<double>(ringed) / static_cast<double>(pixels) : 0.0;
      std::fprintf(stderr, "  a school of %zu px: %.1f %% within 8 px of a ring\n", pixels,
                   100.0 * recall);
      EXPECT_GE(recall, 0.5);
    }
  }
}

}  // namespace
}  // namespace echoslice::render
