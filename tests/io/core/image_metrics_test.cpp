// PSNR (io/core image_metrics.hpp) against values worked out by hand.

#include <cmath>

#include <gtest/gtest.h>

#include "echoslice/io/core/image_metrics.hpp"

namespace echoslice::io {
namespace {

RgbaImage filled(std::uint32_t width, std::uint32_t height, std::uint8_t value) {
  RgbaImage image;
  image.width = width;
  image.height = height;
  image.pixels.assign(std::size_t{width} * height * 4, value);
  return image;
}

TEST(ImageMetrics, PsnrIsTenLogOfPeakSquaredOverTheMeanSquaredErrorOfRgb) {
  const RgbaImage a = filled(4, 3, 100);
  EXPECT_EQ(psnr_db(a, a), 99.0);  // identical
  RgbaImage b = a;
  for (std::size_t i = 0; i < b.pixels.size(); i += 4) {
    b.pixels[i] = 101;    // R off by 1, G and B equal: MSE = 1/3
    b.pixels[i + 3] = 0;  // alpha is not counted
  }
  EXPECT_NEAR(psnr_db(a, b), 10.0 * std::log10(255.0 * 255.0 * 3.0), 1e-9);
  const RgbaImage c = filled(4, 3, 110);  // every channel off by 10: MSE = 100
  EXPECT_NEAR(psnr_db(a, c), 10.0 * std::log10(255.0 * 255.0 / 100.0), 1e-9);  // 28.13 dB
}

}  // namespace
}  // namespace echoslice::io
