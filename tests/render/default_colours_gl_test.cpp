// Issue 22's colour criterion: the default rendering of synthetic sonar shows fish schools and
// the sea bottom in different colours. The masks come from the scene's ground truth
// (SyntheticSurvey::region), not from the image: points of the survey's volume on a grid,
// classified school or seabed and projected through the frame's own camera, mark the pixels
// each covers; pixels both cover are left out.

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include <gtest/gtest.h>
#include <glm/geometric.hpp>

#include "echoslice/io/synthetic/synthetic_survey.hpp"
#include "echoslice/render/core/view_defaults.hpp"
#include "echoslice/render/volume_renderer.hpp"
#include "fixtures/headless_gl_test.hpp"
#include "reference/image_compare.hpp"

namespace echoslice::render {
namespace {

class DefaultColoursGL : public testing::HeadlessGLTest {};

struct MaskColour {
  std::size_t pixels = 0;  // lit pixels under the mask
  double hue_deg = 0.0;    // circular mean of their hues
  double lightness = 0.0;  // mean of (max + min) / 2 of their channels
};

MaskColour colour_under(const io::RgbaImage& image, const std::vector<std::uint8_t>& mask,
                        std::uint8_t label) {
  MaskColour m;
  double sin_sum = 0.0, cos_sum = 0.0;
  for (std::uint32_t y = 0; y < image.height; ++y) {
    for (std::uint32_t x = 0; x < image.width; ++x) {
      if (mask[std::size_t{y} * image.width + x] != label) continue;
      const std::uint8_t* p = image.at(x, y);
      const double r = p[0] / 255.0, g = p[1] / 255.0, b = p[2] / 255.0;
      const double hi = std::max({r, g, b}), lo = std::min({r, g, b});
      if (hi <= 8.0 / 255.0 || hi - lo < 1e-6) continue;  // unlit, or grey (no hue)
      const double d = hi - lo;
      double hue = hi == r   ? std::fmod((g - b) / d, 6.0)
                   : hi == g ? (b - r) / d + 2.0
                             : (r - g) / d + 4.0;
      hue *= 60.0 * std::numbers::pi / 180.0;
      sin_sum += std::sin(hue);
      cos_sum += std::cos(hue);
      m.lightness += 0.5 * (hi + lo);
      ++m.pixels;
    }
  }
  if (m.pixels > 0) {
    m.hue_deg = std::atan2(sin_sum, cos_sum) * 180.0 / std::numbers::pi;
    if (m.hue_deg < 0.0) m.hue_deg += 360.0;
    m.lightness /= static_cast<double>(m.pixels);
  }
  return m;
}

TEST_F(DefaultColoursGL, SyntheticSchoolsAndBottomShowInDifferentColours) {
  io::SyntheticOptions options;
  options.kind = io::SyntheticKind::Sonar;
  options.pings = 64;
  const io::SyntheticSurvey survey(options);
  VolumeRenderer renderer(64);
  double newest_s = 0.0;
  for (std::uint32_t i = 0; i < options.pings; ++i) {
    const io::Scan scan = survey.scan(i);
    newest_s = scan.timestamp_s;
    ASSERT_TRUE(renderer.insert(scan).ok());
  }
  RenderSettings settings;
  settings.width = 384;
  settings.height = 204;
  std::optional<IntensityWindow> window;
  apply_data_defaults({}, 0.0, renderer.store(), window, settings);
  settings.colour_scale = false;  // not part of the scene
  settings.camera = renderer.default_camera(settings);
  const io::RgbaImage image = renderer.render(settings);

  // 1: school, 2: seabed, 3: both (left out).
  std::vector<std::uint8_t> mask(std::size_t{settings.width} * settings.height, 0);
  const double aspect = static_cast<double>(settings.width) / settings.height;
  const glm::dmat4 clip =
      projection_matrix(*settings.camera, aspect, 0.1, 1e5) * view_matrix(*settings.camera);
  const io::Aabb bounds = renderer.live_bounds();
  constexpr int kSteps = 90;
  for (int i = 0; i <= kSteps; ++i) {
    for (int j = 0; j <= kSteps; ++j) {
      for (int k = 0; k <= kSteps; ++k) {
        const glm::dvec3 p = bounds.min + bounds.size() * glm::dvec3(i, j, k) / double(kSteps);
        const io::SyntheticRegion region = survey.region(p, newest_s);
        const std::uint8_t label = region == io::SyntheticRegion::School   ? 1
                                   : region == io::SyntheticRegion::Seabed ? 2
                                                                           : 0;
        if (label == 0) continue;
        const glm::dvec4 c = clip * glm::dvec4(p, 1.0);
        if (c.w <= 0.0) continue;
        const int x = static_cast<int>((c.x / c.w + 1.0) * 0.5 * settings.width);
        const int y = static_cast<int>((1.0 - c.y / c.w) * 0.5 * settings.height);
        if (x < 0 || y < 0 || x >= int(settings.width) || y >= int(settings.height)) continue;
        std::uint8_t& m = mask[std::size_t(y) * settings.width + std::size_t(x)];
        m = m == 0 || m == label ? label : 3;
      }
    }
  }
  const MaskColour schools = colour_under(image, mask, 1);
  const MaskColour bottom = colour_under(image, mask, 2);
  std::fprintf(stderr,
               "schools: %zu px, hue %.0f°, lightness %.2f; bottom: %zu px, hue %.0f°, "
               "lightness %.2f\n",
               schools.pixels, schools.hue_deg, schools.lightness, bottom.pixels, bottom.hue_deg,
               bottom.lightness);
  ASSERT_GT(schools.pixels, 50u) << "the schools are not in view";
  ASSERT_GT(bottom.pixels, 500u) << "the bottom is not in view";
  // The default preset runs blue → cyan → yellow → white; the bottom, 20–30 dB above the
  // schools, sits at its yellow-white end. 60° of hue is the gap between named colours
  // (blue and cyan are 60° apart): anything less could be read as one shade.
  const double apart = std::abs(schools.hue_deg - bottom.hue_deg);
  EXPECT_GE(std::min(apart, 360.0 - apart), 60.0);
  if (::testing::Test::HasFailure()) testing::save_comparison("default_colours", image, image);
}

}  // namespace
}  // namespace echoslice::render
