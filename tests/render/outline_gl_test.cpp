// Temporal outlines on a real GL context: where the rings fall, how thick and which colour,
// against the known geometry and acquisition times of a scene built by hand.

#include <cmath>
#include <functional>

#include <gtest/gtest.h>

#include "echoslice/render/volume_renderer.hpp"
#include "fixtures/headless_gl_test.hpp"
#include "reference/scan_factory.hpp"

namespace echoslice::render {
namespace {

class OutlineGL : public testing::HeadlessGLTest {};

constexpr std::uint32_t kSide = 24;   // scans of 24 × 24 one-metre pixels
constexpr std::uint32_t kImage = 96;  // 96 pixels for 26 m: 3.69 pixels a metre
constexpr double kPixelsPerMetre = kImage / 26.0;

// Two squares, each 6 m wide with a 1 m rim of lower intensity: an old one (in the first
// three scans, taken 10–8 s before the newest) at pixels [2, 8)², a recent one (the last
// three scans, 2–0 s) at [15, 21)². Scan k lies in the plane y = k, taken at k seconds.
std::vector<io::Scan> two_squares() {
  std::vector<io::Scan> scans;
  for (int k = 0; k <= 10; ++k) {
    io::Scan scan = testing::make_scan(kSide, kSide);
    for (std::uint32_t v = 0; v < kSide; ++v) {
      for (std::uint32_t u = 0; u < kSide; ++u) {
        auto square = [&](std::uint32_t at) -> std::uint8_t {
          if (u < at || u >= at + 6 || v < at || v >= at + 6) return 0;
          const bool rim = u == at || u == at + 5 || v == at || v == at + 5;
          return rim ? 200 : 255;
        };
        std::uint8_t value = 0;
        if (k <= 2) value = square(2);
        if (k >= 8) value = square(15);
        scan.pixels[v * kSide + u] = value;
      }
    }
    testing::place_in_vertical_plane(scan, k, k);
    scans.push_back(scan);
  }
  return scans;
}

RenderSettings facing_the_squares() {
  RenderSettings settings;
  settings.width = kImage;
  settings.height = kImage;
  Camera camera;
  camera.eye = {12.0, -40.0, -12.0};
  camera.target = {12.0, 5.0, -12.0};
  camera.up = {0.0, 0.0, 1.0};
  camera.ortho_height_m = 26.0;
  settings.camera = camera;
  settings.sample_spacing_m = 0.25;
  settings.light.enabled = false;
  settings.transfer = TransferFunction(
      0.5, {{0.0, {0.2, 0.4, 0.8, 0.0}}, {0.5, {0.2, 0.4, 0.8, 0.0}}, {1.0, {0.2, 0.4, 0.8, 0.5}}});
  settings.outlines.enabled = true;
  settings.outlines.threshold = 0.7;  // the rims (0.78) and cores (1.0) are members
  settings.outlines.bands = 5;
  settings.outlines.band_duration_s = 2.5;  // a 12.5 s window
  settings.outlines.scale_px = 8.0;
  settings.measures.legend = false;  // the outlines alone (measures_test.cpp tests the legend)
  return settings;
}

io::RgbaImage render(const RenderSettings& settings) {
  const auto scans = two_squares();
  VolumeRenderer renderer(static_cast<std::uint32_t>(scans.size()));
  for (const io::Scan& scan : scans) EXPECT_TRUE(renderer.insert(scan).ok());
  return renderer.render(settings);
}

bool same_pixel(const io::RgbaImage& a, const io::RgbaImage& b, std::uint32_t i, std::uint32_t j) {
  return std::equal(a.at(i, j), a.at(i, j) + 3, b.at(i, j));
}

// Distance in pixels from pixel (i, j)'s centre to the silhouette (the boundary) of the
// square whose members span world x ∈ [x0, x0 + w], z ∈ [−(z0 + w), −z0].
double distance_to_outline(std::uint32_t i, std::uint32_t j, double first, double width) {
  // The view spans x from −1 m and z from +1 m down; pixel centres at +½.
  const double x = -1.0 + (i + 0.5) / kPixelsPerMetre;
  const double z = 1.0 - (j + 0.5) / kPixelsPerMetre;
  const double lo_x = first, hi_x = first + width, lo_z = -(first + width), hi_z = -first;
  const double dx = std::max({lo_x - x, 0.0, x - hi_x});
  const double dz = std::max({lo_z - z, 0.0, z - hi_z});
  const double outside = std::hypot(dx, dz);
  const double inside = std::min({x - lo_x, hi_x - x, z - lo_z, hi_z - z});
  return (outside > 0.0 ? outside : inside) * kPixelsPerMetre;
}

struct Ring {
  std::size_t pixels = 0;
  std::size_t strays = 0;  // outline pixels near neither square
  std::vector<const std::uint8_t*> colours;
};

// Outline pixels: where the outlined frame differs from the plain one.
std::pair<Ring, Ring> rings(const io::RgbaImage& outlined, const io::RgbaImage& plain) {
  Ring old_ring, new_ring;
  for (std::uint32_t j = 0; j < kImage; ++j) {
    for (std::uint32_t i = 0; i < kImage; ++i) {
      if (same_pixel(outlined, plain, i, j)) continue;
      const double to_old = distance_to_outline(i, j, 2.0, 6.0);
      const double to_new = distance_to_outline(i, j, 15.0, 6.0);
      if (to_old <= to_new && to_old <= 9.5) {
        ++old_ring.pixels;
        old_ring.colours.push_back(outlined.at(i, j));
      } else if (to_new < to_old && to_new <= 9.5) {
        ++new_ring.pixels;
        new_ring.colours.push_back(outlined.at(i, j));
      } else {
        ++old_ring.strays;
      }
    }
  }
  return {old_ring, new_ring};
}

TEST_F(OutlineGL, RingsHugTheSilhouettesThickerAndBrighterWhenRecent) {
  RenderSettings settings = facing_the_squares();
  const io::RgbaImage outlined = render(settings);
  settings.outlines.enabled = false;
  const io::RgbaImage plain = render(settings);
  const auto [old_ring, new_ring] = rings(outlined, plain);
  // Within the band of the largest radius (8 px, + ½ for pixel centres, + 1 for the
  // reconstruction's half-metre interpolation at the edges) of a silhouette, nowhere else.
  EXPECT_EQ(old_ring.strays, 0u);
  EXPECT_GT(old_ring.pixels, 20u);
  EXPECT_GT(new_ring.pixels, 20u);
  // Radius 8·T: T ≈ 1 for the recent square, ≈ 0.4 for the old one.
  EXPECT_GT(new_ring.pixels, 2 * old_ring.pixels)
      << "recent " << new_ring.pixels << ", old " << old_ring.pixels;
  // Colours by band: the recent square's newest samples are 0 s old (band 0, white); the
  // old square's ≈ 7.75 s (its rim fades out a quarter metre past the third scan), T ≈ 0.38,
  // band ⌊(1 − T)·5⌋ = 3.
  const auto bands = default_band_colours(5);
  auto expect_band = [](const Ring& ring, const glm::dvec3& colour, const char* name) {
    for (const std::uint8_t* p : ring.colours) {
      for (int c = 0; c < 3; ++c) {
        ASSERT_NEAR(p[c], std::round(255.0 * colour[c]), 1.0) << name << " channel " << c;
      }
    }
  };
  expect_band(new_ring, bands[0], "recent");
  expect_band(old_ring, bands[3], "old");
}

TEST_F(OutlineGL, ThresholdChangesTheOutlineNotTheVolume) {
  RenderSettings settings = facing_the_squares();
  settings.outlines.enabled = false;
  const io::RgbaImage plain = render(settings);
  settings.outlines.enabled = true;
  settings.outlines.threshold = 0.7;
  const io::RgbaImage rims = render(settings);
  settings.outlines.threshold = 0.9;  // only the cores
  const io::RgbaImage cores = render(settings);
  std::size_t differ = 0, volume_changed = 0;
  for (std::uint32_t j = 0; j < kImage; ++j) {
    for (std::uint32_t i = 0; i < kImage; ++i) {
      const bool rim_outline = !same_pixel(rims, plain, i, j);
      const bool core_outline = !same_pixel(cores, plain, i, j);
      differ += rim_outline != core_outline ? 1 : 0;
      // Wherever neither frame draws an outline, both show the plain volume exactly.
      if (!rim_outline && !core_outline) volume_changed += same_pixel(rims, cores, i, j) ? 0 : 1;
    }
  }
  EXPECT_GT(differ, 10u);
  EXPECT_EQ(volume_changed, 0u);
}

}  // namespace
}  // namespace echoslice::render
