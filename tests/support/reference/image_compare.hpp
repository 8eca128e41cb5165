#pragma once
// Image comparison with stated max and mean tolerances. On failure the actual, expected and
// diff images go to the test output folder ($ECHOSLICE_TEST_OUTPUT, default
// $TMPDIR/echoslice-test-output) and their paths are printed.

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "echoslice/io/core/rgba_image.hpp"

namespace echoslice::testing {

struct ImageDifference {
  int max = 0;                  // largest |difference| of any RGB channel, in levels
  double mean = 0.0;            // mean |difference| over all RGB channels
  double fraction_above = 0.0;  // fraction of pixels with a channel beyond `outlier_levels`
};

inline ImageDifference difference(const io::RgbaImage& a, const io::RgbaImage& b,
                                  int outlier_levels) {
  ImageDifference d;
  std::size_t outliers = 0, total = 0;
  for (std::size_t p = 0; p < a.pixels.size() / 4; ++p) {
    int pixel_max = 0;
    for (int c = 0; c < 3; ++c) {
      const int delta = std::abs(int(a.pixels[4 * p + c]) - int(b.pixels[4 * p + c]));
      pixel_max = std::max(pixel_max, delta);
      d.mean += delta;
      ++total;
    }
    d.max = std::max(d.max, pixel_max);
    outliers += pixel_max > outlier_levels ? 1 : 0;
  }
  d.mean /= static_cast<double>(std::max<std::size_t>(total, 1));
  d.fraction_above = static_cast<double>(outliers) / static_cast<double>(a.pixels.size() / 4);
  return d;
}

// Box-filtered to 1/factor of the size: averages out which of two renderers covers the
// pixels of polygons thinner than a pixel, and keeps systematic differences.
inline io::RgbaImage downsample(const io::RgbaImage& image, std::uint32_t factor) {
  io::RgbaImage out;
  out.width = image.width / factor;
  out.height = image.height / factor;
  out.pixels.resize(std::size_t{out.width} * out.height * 4);
  for (std::uint32_t y = 0; y < out.height; ++y) {
    for (std::uint32_t x = 0; x < out.width; ++x) {
      for (int c = 0; c < 4; ++c) {
        double sum = 0.0;
        for (std::uint32_t j = 0; j < factor; ++j) {
          for (std::uint32_t i = 0; i < factor; ++i)
            sum += image.at(x * factor + i, y * factor + j)[c];
        }
        out.at(x, y)[c] = static_cast<std::uint8_t>(std::lround(sum / (factor * factor)));
      }
    }
  }
  return out;
}

inline std::filesystem::path test_output_dir() {
  const char* configured = std::getenv("ECHOSLICE_TEST_OUTPUT");
  const char* tmp = std::getenv("TMPDIR");
  std::filesystem::path dir =
      configured && *configured
          ? std::filesystem::path(configured)
          : std::filesystem::path(tmp && *tmp ? tmp : "/tmp") / "echoslice-test-output";
  std::filesystem::create_directories(dir);
  return dir;
}

inline void save_comparison(const std::string& name, const io::RgbaImage& actual,
                            const io::RgbaImage& expected) {
  const auto dir = test_output_dir();
  io::RgbaImage diff = actual;
  for (std::size_t i = 0; i < diff.pixels.size(); i += 4) {
    for (int c = 0; c < 3; ++c) {
      // Differences amplified 8× so small ones show.
      diff.pixels[i + c] = static_cast<std::uint8_t>(
          std::min(255, 8 * std::abs(int(actual.pixels[i + c]) - int(expected.pixels[i + c]))));
    }
    diff.pixels[i + 3] = 255;
  }
  (void)io::write_image(dir / (name + ".actual.png"), actual);
  (void)io::write_image(dir / (name + ".expected.png"), expected);
  (void)io::write_image(dir / (name + ".diff.png"), diff);
  std::fprintf(stderr, "saved %s.{actual,expected,diff}.png in %s\n", name.c_str(),
               dir.string().c_str());
}

// Expects `actual` to match `expected`: at most `max_fraction` of the pixels differ by more
// than `outlier_levels` in a channel, and the mean difference is at most `max_mean`.
inline void expect_images_close(const std::string& name, const io::RgbaImage& actual,
                                const io::RgbaImage& expected, int outlier_levels,
                                double max_fraction, double max_mean) {
  ASSERT_EQ(actual.width, expected.width);
  ASSERT_EQ(actual.height, expected.height);
  const ImageDifference d = difference(actual, expected, outlier_levels);
  std::fprintf(stderr, "%s: max %d, mean %.4f, %.3f%% of pixels beyond %d levels\n", name.c_str(),
               d.max, d.mean, 100.0 * d.fraction_above, outlier_levels);
  const bool ok = d.fraction_above <= max_fraction && d.mean <= max_mean;
  EXPECT_TRUE(ok) << name << ": max " << d.max << ", mean " << d.mean << ", "
                  << 100.0 * d.fraction_above << "% beyond " << outlier_levels
                  << " levels (allowed " << 100.0 * max_fraction << "%, mean " << max_mean << ")";
  if (!ok) save_comparison(name, actual, expected);
}

}  // namespace echoslice::testing
