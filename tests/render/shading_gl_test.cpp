// Multidirectional occlusion shading and chromatic shadows on a real GL context, against
// the CPU reference of docs/rendering.md ("Shading") and against the geometry of shadows:
// where they fall, and how their penumbra grows.

#include <algorithm>
#include <cmath>
#include <functional>

#include <gtest/gtest.h>

#include "cpu_reference.hpp"
#include "echoslice/render/volume_renderer.hpp"
#include "fixtures/headless_gl_test.hpp"
#include "reference/image_compare.hpp"
#include "reference/scan_factory.hpp"

namespace echoslice::render {
namespace {

using echoslice::testing::expect_images_close;

class ShadingGL : public testing::HeadlessGLTest {};

constexpr std::uint32_t kSide = 24;  // scans of 24 × 24 one-metre pixels

// A scan in the vertical plane y = `y`: plane x → world x (0..24 m), plane y → world −z
// (0..−24 m), so pixel (u, v) sits at x = u + ½, z = −(v + ½).
io::Scan slab(double y, double timestamp,
              const std::function<std::uint8_t(std::uint32_t, std::uint32_t)>& value) {
  io::Scan scan = testing::make_scan(kSide, kSide);
  for (std::uint32_t v = 0; v < kSide; ++v) {
    for (std::uint32_t u = 0; u < kSide; ++u) scan.pixels[v * kSide + u] = value(u, v);
  }
  testing::place_in_vertical_plane(scan, y, timestamp);
  return scan;
}

// An opaque square occluder (pixels [4, 10)², upper left as seen from −y) in the slabs
// y = 0 and 1, clear water up to the wall, a uniform semi-opaque wall in the last two slabs
// at `wall_y` − 1 and `wall_y`. Without the occluder the same scans are clear there.
std::vector<io::Scan> occluder_and_wall(int wall_y, bool with_occluder) {
  std::vector<io::Scan> scans;
  for (int y = 0; y <= wall_y; ++y) {
    scans.push_back(slab(y, y, [&](std::uint32_t u, std::uint32_t v) -> std::uint8_t {
      if (y >= wall_y - 1) return 170;
      const bool square = u >= 4 && u < 10 && v >= 4 && v < 10;
      return (y <= 1 && square && with_occluder) ? 255 : 0;
    }));
  }
  return scans;
}

TransferFunction occluder_transfer() {
  return TransferFunction(0.5, {{0.0, {1.0, 1.0, 1.0, 0.0}},
                                {0.4, {1.0, 1.0, 1.0, 0.0}},
                                {0.6, {0.8, 0.8, 0.8, 0.3}},
                                {1.0, {1.0, 1.0, 1.0, 0.9}}});
}

// Looking along +y at the wall: image right = +x, image up = +z, orthographic.
RenderSettings facing_the_wall(std::uint32_t size, double wall_y) {
  RenderSettings settings;
  settings.width = size;
  settings.height = size;
  Camera camera;
  camera.eye = {12.0, -40.0, -12.0};
  camera.target = {12.0, wall_y, -12.0};
  camera.up = {0.0, 0.0, 1.0};
  camera.ortho_height_m = 26.0;
  settings.camera = camera;
  settings.sample_spacing_m = 0.25;
  settings.transfer = occluder_transfer();
  settings.shadows.transfer = black_shadows();
  settings.light.tilt_deg = 35.0;
  settings.light.azimuth_deg = 45.0;  // from the upper left
  settings.light.aperture_deg = 5.0;
  return settings;
}

io::RgbaImage render(const std::vector<io::Scan>& scans, const RenderSettings& settings) {
  VolumeRenderer renderer(static_cast<std::uint32_t>(scans.size()));
  for (const io::Scan& scan : scans) EXPECT_TRUE(renderer.insert(scan).ok());
  return renderer.render(settings);
}

double luminance(const io::RgbaImage& image, std::uint32_t i, std::uint32_t j) {
  const std::uint8_t* p = image.at(i, j);
  return (p[0] + p[1] + p[2]) / (3.0 * 255.0);
}

// How much darker the wall is with the occluder than without, where the occluder itself is
// not in view (its own pixels are bright in both).
struct Shadow {
  std::vector<double> darkness;    // per pixel, row-major
  double column = 0.0, row = 0.0;  // darkness-weighted centre
  double total = 0.0;
};
Shadow shadow_of(const io::RgbaImage& lit, const io::RgbaImage& with, const io::RgbaImage& without,
                 const io::RgbaImage& unshaded_with, const io::RgbaImage& unshaded_without) {
  Shadow s;
  s.darkness.assign(std::size_t{lit.width} * lit.height, 0.0);
  (void)lit;
  for (std::uint32_t j = 0; j < with.height; ++j) {
    for (std::uint32_t i = 0; i < with.width; ++i) {
      const bool occluder_in_view =
          std::abs(luminance(unshaded_with, i, j) - luminance(unshaded_without, i, j)) > 0.02;
      if (occluder_in_view) continue;
      const double d = std::max(luminance(without, i, j) - luminance(with, i, j), 0.0);
      s.darkness[std::size_t{j} * with.width + i] = d;
      s.column += d * (i + 0.5);
      s.row += d * (j + 0.5);
      s.total += d;
    }
  }
  if (s.total > 0.0) {
    s.column /= s.total;
    s.row /= s.total;
  }
  return s;
}

Shadow cast_shadow(int wall_y, const RenderSettings& shaded) {
  RenderSettings unshaded = shaded;
  unshaded.light.enabled = false;
  const auto with = occluder_and_wall(wall_y, true);
  const auto without = occluder_and_wall(wall_y, false);
  const io::RgbaImage lit_with = render(with, shaded);
  return shadow_of(lit_with, lit_with, render(without, shaded), render(with, unshaded),
                   render(without, unshaded));
}

TEST_F(ShadingGL, ShadowFallsAwayFromTheLight) {
  const RenderSettings settings = facing_the_wall(96, 10);
  const Shadow shadow = cast_shadow(10, settings);
  ASSERT_GT(shadow.total, 5.0) << "no shadow on the wall";
  // The occluder's image centre: x = 7 m, z = −7 m; the view spans x from −1 m (left edge)
  // and z from +1 m (top edge), 96 pixels for 26 m.
  const double pixels_per_metre = 96.0 / 26.0;
  const double occluder_column = (7.0 - -1.0) * pixels_per_metre;
  const double occluder_row = (1.0 - -7.0) * pixels_per_metre;
  // Light from the upper left, 35° off the view axis, the wall ~9 m behind: the shadow's
  // centre lies about 9·tan 35° ≈ 6.3 m away along the lower-right diagonal (4.5 m each way).
  // (The centre of what is visible beside the occluder's own image lies a little further.)
  EXPECT_GT(shadow.column - occluder_column, 3.5 * pixels_per_metre);
  EXPECT_GT(shadow.row - occluder_row, 3.5 * pixels_per_metre);
  EXPECT_LT(shadow.column - occluder_column, 5.5 * pixels_per_metre);
  EXPECT_LT(shadow.row - occluder_row, 5.5 * pixels_per_metre);
  // With the light on the view axis (head-light occlusion) the shadow stays behind it.
  RenderSettings head_light = settings;
  head_light.light.tilt_deg = 0.0;
  const Shadow behind = cast_shadow(10, head_light);
  EXPECT_NEAR(behind.column, occluder_column, 1.0 * pixels_per_metre);
  EXPECT_NEAR(behind.row, occluder_row, 1.0 * pixels_per_metre);

  // Mirror the light to the upper right: the shadow moves to the lower left.
  RenderSettings mirrored = settings;
  mirrored.light.azimuth_deg = -45.0;
  const Shadow other = cast_shadow(10, mirrored);
  EXPECT_LT(other.column - occluder_column, -3.5 * pixels_per_metre);
  EXPECT_GT(other.row - occluder_row, 3.5 * pixels_per_metre);
}

// Pixels between 10 % and 90 % of the shadow's deepest darkness: the penumbra's area.
std::size_t penumbra_pixels(const Shadow& s) {
  double deepest = 0.0;
  for (double d : s.darkness) deepest = std::max(deepest, d);
  std::size_t count = 0;
  for (double d : s.darkness) count += (d > 0.1 * deepest && d < 0.9 * deepest) ? 1 : 0;
  return count;
}

TEST_F(ShadingGL, PenumbraWidensWithApertureAndDistance) {
  // Incremental blurring spreads a shadow edge by √(n) kernels over n slices, a standard
  // deviation of about √(L·Δ)·tan θ / 2 at distance L behind the occluder with slice spacing
  // Δ: with Δ = 1 m, θ = 30° at L = 8 m that is ~0.8 m (3 pixels), at 16 m ~1.2 m; θ = 5°
  // stays within a pixel.
  RenderSettings narrow = facing_the_wall(96, 12);
  narrow.sample_spacing_m = 1.0;
  narrow.light.tilt_deg = 20.0;
  narrow.light.aperture_deg = 5.0;
  narrow.shadows.buffer_divisor = 1;  // a grid as fine as the frame: the edge is the blur's own
  RenderSettings wide = narrow;
  wide.light.aperture_deg = 30.0;
  const std::size_t near_narrow = penumbra_pixels(cast_shadow(8, narrow));
  const std::size_t near_wide = penumbra_pixels(cast_shadow(8, wide));
  const std::size_t far_wide = penumbra_pixels(cast_shadow(16, wide));
  EXPECT_GT(near_wide, near_narrow + near_narrow / 2)
      << "aperture 30° against 5°: " << near_wide << " against " << near_narrow;
  EXPECT_GT(far_wide, near_wide + near_wide / 8)
      << "wall 16 m against 8 m behind: " << far_wide << " against " << near_wide;
}

TEST_F(ShadingGL, ShadingWithZeroBlendIsExactlyTheUnshadedImage) {
  // The shaded path (steps, the occlusion grid, two render targets) composites exactly as
  // the unshaded one when the shadow transfer function never blends.
  const auto scans = occluder_and_wall(10, true);
  RenderSettings unshaded = facing_the_wall(80, 10);
  unshaded.light.enabled = false;
  RenderSettings shaded = facing_the_wall(80, 10);
  shaded.shadows.transfer = ShadowTransferFunction(
      ColourSpace::Rgb, {{0.0, glm::dvec3(0.0), 0.0}, {1.0, glm::dvec3(0.0), 0.0}});
  for (double tilt : {35.0, 150.0}) {  // front to back, and back to front (light behind)
    shaded.light.tilt_deg = tilt;
    expect_images_close("zero_blend_tilt_" + std::to_string(int(tilt)), render(scans, shaded),
                        render(scans, unshaded), 1, 0.0, 0.02);
  }
  // The same with a pair of different faces (the wall's scans at half the resolution), which
  // the shaded slice variant then samples face by face.
  auto mixed = scans;
  for (std::size_t i = mixed.size() - 2; i < mixed.size(); ++i) {
    io::Scan coarse = testing::make_scan(kSide / 2, kSide / 2);
    std::fill(coarse.pixels.begin(), coarse.pixels.end(), std::uint8_t{170});
    testing::place_in_vertical_plane(coarse, mixed[i].pose[3].y, mixed[i].timestamp_s);
    coarse.geometry = io::CartesianGeometry{{2.0, 2.0}, {0.0, 0.0}};
    mixed[i] = std::move(coarse);
  }
  expect_images_close("zero_blend_mixed_faces", render(mixed, shaded), render(mixed, unshaded), 1,
                      0.0, 0.02);
}

TEST_F(ShadingGL, AgreesWithTheCpuReference) {
  // Small frames: the reference is a per-pixel, per-plane loop in double precision. The GL
  // side works in float with llvmpipe's 8-bit texture-filter weights for the u8 store, so
  // single pixels on the occluder's edges may differ by a few levels; blocks agree closely.
  struct Case {
    const char* name;
    std::function<void(RenderSettings&)> change;
  };
  const auto scans = occluder_and_wall(10, true);
  for (const Case& c : {
           Case{"orthographic", [](RenderSettings&) {}},
           Case{"perspective",
                [](RenderSettings& s) {
                  s.camera->ortho_height_m.reset();
                  s.camera->vertical_fov_deg = 30.0;
                  s.camera->eye = {6.0, -36.0, -4.0};
                }},
           Case{"light_behind", [](RenderSettings& s) { s.light.tilt_deg = 145.0; }},
           Case{"blue_linear_divisor_2",
                [](RenderSettings& s) {
                  s.shadows.transfer = blue_shadows();
                  s.light.falloff = Falloff::Linear;
                  s.shadows.buffer_divisor = 2;
                  s.shadows.planes_per_step = 3;
                }},
           Case{"kernel_wider_than_the_stencil",
                [](RenderSettings& s) {  // 1.5 m slices, 40°: the elliptical taps, not the stencil
                  s.sample_spacing_m = 1.5;
                  s.light.aperture_deg = 40.0;
                  s.light.tilt_deg = 5.0;
                  s.shadows.buffer_divisor = 1;
                }},
           Case{"wide_aperture_full_resolution",
                [](RenderSettings& s) {
                  s.light.aperture_deg = 30.0;
                  s.light.tilt_deg = 10.0;
                  s.shadows.buffer_divisor = 1;
                }},
       }) {
    RenderSettings settings = facing_the_wall(48, 10);
    c.change(settings);
    const io::RgbaImage gl = render(scans, settings);
    const auto reference =
        testing::render_reference(scans, static_cast<std::uint32_t>(scans.size()), settings);
    std::size_t covered = 0;
    for (double a : reference.alpha) covered += a > 0.05 ? 1 : 0;
    EXPECT_GT(covered, reference.alpha.size() / 4) << c.name << ": the wall is not in view";
    expect_images_close(std::string("shading_") + c.name, gl, reference.image, 6, 0.03, 0.5);
    expect_images_close(std::string("shading_") + c.name + "_4x4", testing::downsample(gl, 4),
                        testing::downsample(reference.image, 4), 3, 0.0, 0.2);
  }
}

TEST_F(ShadingGL, DefaultShadowsAreBlueToned) {
  RenderSettings settings = facing_the_wall(96, 10);
  settings.shadows.transfer = default_shadows();
  const Shadow blue = cast_shadow(10, settings);
  settings.shadows.transfer = black_shadows();
  const Shadow black = cast_shadow(10, settings);
  // Where black shadows are deepest, the default shadow keeps more light, and more blue
  // than red.
  const auto with = occluder_and_wall(10, true);
  settings.shadows.transfer = default_shadows();
  const io::RgbaImage image = render(with, settings);
  std::size_t deepest = 0;
  for (std::size_t k = 0; k < black.darkness.size(); ++k) {
    if (black.darkness[k] > black.darkness[deepest]) deepest = k;
  }
  const std::uint8_t* p = image.at(static_cast<std::uint32_t>(deepest % image.width),
                                   static_cast<std::uint32_t>(deepest / image.width));
  EXPECT_GT(int(p[2]), int(p[0]) + 20) << "r " << int(p[0]) << " b " << int(p[2]);
  EXPECT_LT(blue.darkness[deepest], black.darkness[deepest]);
}

TEST_F(ShadingGL, OneRendererFollowsChangesOfTheShadowColours) {
  // The shadow table is uploaded only when the function changes: switching must still show.
  const auto scans = occluder_and_wall(10, true);
  VolumeRenderer renderer(static_cast<std::uint32_t>(scans.size()));
  for (const io::Scan& scan : scans) ASSERT_TRUE(renderer.insert(scan).ok());
  RenderSettings settings = facing_the_wall(64, 10);
  settings.shadows.transfer = black_shadows();
  const io::RgbaImage black = renderer.render(settings);
  settings.shadows.transfer = blue_shadows();
  const io::RgbaImage blue = renderer.render(settings);
  settings.shadows.transfer = black_shadows();
  const io::RgbaImage black_again = renderer.render(settings);
  EXPECT_NE(black.pixels, blue.pixels);
  EXPECT_EQ(black.pixels, black_again.pixels);
}

}  // namespace
}  // namespace echoslice::render
