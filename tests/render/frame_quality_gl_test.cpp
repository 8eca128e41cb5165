// The frame-time budget's levers on a real GL context: a frame rendered at half the pixels is
// the smaller frame scaled up (against the renderer's own half-size frame, scaled up by a
// bilinear filter written here); fewer planes keep the picture (PSNR against full quality,
// the opacity correction keeping each path's opacity) and never fall below the floor.

#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>

#include "echoslice/io/core/image_metrics.hpp"
#include "echoslice/io/synthetic/synthetic_survey.hpp"
#include "echoslice/render/core/frame_quality.hpp"
#include "echoslice/render/volume_renderer.hpp"
#include "fixtures/headless_gl_test.hpp"
#include "reference/image_compare.hpp"

namespace echoslice::render {
namespace {

using echoslice::testing::expect_images_close;

class FrameQualityGL : public testing::HeadlessGLTest {};

void insert_sonar(VolumeRenderer& renderer, std::uint32_t pings) {
  io::SyntheticOptions options;
  options.kind = io::SyntheticKind::Sonar;
  options.pings = pings;
  options.width = 45;
  options.height = 128;
  options.seed = 5;
  const io::SyntheticSurvey survey(options);
  for (std::uint32_t i = 0; i < pings; ++i) ASSERT_TRUE(renderer.insert(survey.scan(i)).ok());
}

// Upscaled as GL's bilinear filter does with clamp-to-edge: output pixel centre x + ½ maps
// to source (x + ½) · s − ½.
io::RgbaImage bilinear_upscale(const io::RgbaImage& small, std::uint32_t width,
                               std::uint32_t height) {
  io::RgbaImage out;
  out.width = width;
  out.height = height;
  out.pixels.resize(std::size_t{width} * height * 4);
  const double sx = static_cast<double>(small.width) / width;
  const double sy = static_cast<double>(small.height) / height;
  const auto at = [&](int x, int y, int c) {
    x = std::clamp(x, 0, static_cast<int>(small.width) - 1);
    y = std::clamp(y, 0, static_cast<int>(small.height) - 1);
    return static_cast<double>(
        small.at(static_cast<std::uint32_t>(x), static_cast<std::uint32_t>(y))[c]);
  };
  for (std::uint32_t y = 0; y < height; ++y) {
    for (std::uint32_t x = 0; x < width; ++x) {
      const double u = (x + 0.5) * sx - 0.5, v = (y + 0.5) * sy - 0.5;
      const int x0 = static_cast<int>(std::floor(u)), y0 = static_cast<int>(std::floor(v));
      const double fx = u - x0, fy = v - y0;
      for (int c = 0; c < 4; ++c) {
        const double value = (1 - fy) * ((1 - fx) * at(x0, y0, c) + fx * at(x0 + 1, y0, c)) +
                             fy * ((1 - fx) * at(x0, y0 + 1, c) + fx * at(x0 + 1, y0 + 1, c));
        out.at(x, y)[c] = static_cast<std::uint8_t>(std::lround(value));
      }
    }
  }
  return out;
}

// Shaded (the default light), black background: the composite adds nothing to the volume,
// so the half-size frame's 8-bit pixels and the scaled one differ only by where each rounds.
TEST_F(FrameQualityGL, HalfThePixelsIsTheHalfSizeFrameScaledUp) {
  VolumeRenderer renderer(32);
  insert_sonar(renderer, 24);
  RenderSettings half;
  half.width = 96;
  half.height = 48;
  const io::RgbaImage small = renderer.render(half);
  RenderSettings scaled = half;
  scaled.width = 192;
  scaled.height = 96;
  scaled.render_scale = 0.5;
  const io::RgbaImage frame = renderer.render(scaled);
  const std::uint32_t scaled_planes = renderer.last_frame().planes;
  ASSERT_EQ(frame.width, 192u);
  ASSERT_EQ(frame.height, 96u);
  std::size_t lit = 0;
  for (std::size_t i = 0; i < small.pixels.size(); i += 4) lit += small.pixels[i + 1] > 16 ? 1 : 0;
  ASSERT_GT(lit, small.pixels.size() / 4 / 20) << "a dark frame proves nothing";
  // Rounding: the GL filter works on the float accumulation, the reference on its 8-bit
  // rounding, so a channel may differ by one level (two where both round apart).
  expect_images_close("frame_quality_half_pixels", frame, bilinear_upscale(small, 192, 96), 2, 0.0,
                      0.5);
  (void)renderer.render(half);
  EXPECT_EQ(scaled_planes, renderer.last_frame().planes)
      << "the scaled frame's planes are the half-size frame's";
}

// Opacity-corrected compositing keeps each path's opacity through fewer, thicker slabs; what
// changes is the depths where the speckled bottom is sampled. A quarter of the planes keeps
// this small frame, where the volume fills half the pixels, within 25 dB of the full one (the
// budget's figures on the default survey are in docs/performance.md).
TEST_F(FrameQualityGL, FewerPlanesKeepThePictureAndTheCapIsTheCount) {
  VolumeRenderer renderer(64);
  insert_sonar(renderer, 48);
  RenderSettings full;
  full.width = 160;
  full.height = 96;
  const io::RgbaImage reference = renderer.render(full);
  const std::uint32_t full_planes = renderer.last_frame().planes;
  EXPECT_EQ(renderer.last_frame().configured_planes, full_planes);
  ASSERT_GT(full_planes, 200u);

  RenderSettings quarter = full;
  quarter.max_planes = full_planes / 4;
  const io::RgbaImage fewer = renderer.render(quarter);
  EXPECT_EQ(renderer.last_frame().planes, full_planes / 4);
  EXPECT_EQ(renderer.last_frame().configured_planes, full_planes);
  EXPECT_GE(io::psnr_db(fewer, reference), 25.0);

  RenderSettings more = full;
  more.max_planes = full_planes + 10;  // a cap above the count changes nothing
  EXPECT_EQ(renderer.render(more).pixels, reference.pixels);
}

}  // namespace
}  // namespace echoslice::render
