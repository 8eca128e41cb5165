// The per-scan histogram and coverage that the defaults are fitted to, on scans whose pixels
// are known: every count and maximum below is worked out from the pixels written here.

#include "echoslice/reconstruction/intensity_summary.hpp"

#include <cstring>
#include <numeric>

#include <gtest/gtest.h>

namespace echoslice::reconstruction {
namespace {

io::Scan u8_scan(std::uint32_t width, std::uint32_t height) {
  io::Scan scan;
  scan.width = width;
  scan.height = height;
  scan.pixels.assign(std::size_t{width} * height, 0);
  return scan;
}

TEST(IntensitySummary, CountsEveryValidPixelInItsBin) {
  io::Scan scan = u8_scan(16, 16);
  for (std::size_t i = 0; i < scan.pixels.size(); ++i)
    scan.pixels[i] = static_cast<std::uint8_t>(i);
  const IntensitySummary summary = summarise_intensities(scan);
  // u8 value k is intensity k/255, in bin ⌊k/255 · 256⌋: k for k < 255, and 255 for 255.
  std::uint64_t total = 0;
  for (std::size_t b = 0; b < kHistogramBins; ++b) {
    EXPECT_EQ(summary.histogram[b], 1u) << "bin " << b;
    total += summary.histogram[b];
  }
  EXPECT_EQ(total, 256u);
}

TEST(IntensitySummary, OnlyTheValidExtentCounts) {
  io::Scan scan = u8_scan(16, 16);
  std::fill(scan.pixels.begin(), scan.pixels.end(), 200);
  scan.valid_extent = io::PixelRect{4, 4, 8, 8};
  for (std::uint32_t v = 4; v < 12; ++v) {
    for (std::uint32_t u = 4; u < 12; ++u) scan.pixels[v * 16 + u] = 10;
  }
  const IntensitySummary summary = summarise_intensities(scan);
  EXPECT_EQ(summary.histogram[10], 64u);  // 10/255 · 256 = 10.04
  EXPECT_EQ(std::accumulate(summary.histogram.begin(), summary.histogram.end(), 0u), 64u);
}

TEST(IntensitySummary, CellMaximaFollowTheCoverageGrid) {
  io::Scan scan = u8_scan(64, 32);                  // cells of 8 × 4 pixels
  scan.pixels[(4 * 3 + 1) * 64 + 8 * 5 + 2] = 255;  // in cell (5, 3)
  scan.pixels[0] = 51;                              // in cell (0, 0)
  const IntensitySummary summary = summarise_intensities(scan);
  for (std::uint32_t j = 0; j < kCoverageGrid; ++j) {
    for (std::uint32_t i = 0; i < kCoverageGrid; ++i) {
      const float expected = i == 5 && j == 3 ? 1.0f : i == 0 && j == 0 ? 0.2f : 0.0f;
      EXPECT_FLOAT_EQ(summary.cell_max[j * kCoverageGrid + i], expected) << i << "," << j;
    }
  }
  EXPECT_EQ(coverage_cell(scan.valid_rect(), 5, 3), (io::PixelRect{40, 12, 8, 4}));
}

TEST(IntensitySummary, ReadsF32AndU16OnTheSameScale) {
  io::Scan f32 = u8_scan(2, 1);
  f32.pixel_format = io::PixelFormat::F32;
  f32.pixels.resize(8);
  const float values[2] = {0.25f, 0.75f};
  std::memcpy(f32.pixels.data(), values, 8);
  const IntensitySummary a = summarise_intensities(f32);
  EXPECT_EQ(a.histogram[64], 1u);
  EXPECT_EQ(a.histogram[192], 1u);
  io::Scan u16 = u8_scan(1, 1);
  u16.pixel_format = io::PixelFormat::U16;
  u16.pixels = {0xff, 0xff};  // 65535: intensity 1, the last bin
  EXPECT_EQ(summarise_intensities(u16).histogram[kHistogramBins - 1], 1u);
}

TEST(IntensityHistogram, QuantilesAreLinearWithinABin) {
  IntensitySummary summary;
  summary.histogram[0] = 50;
  summary.histogram[128] = 50;
  IntensityHistogram histogram;
  histogram.add(summary);
  histogram.add(summary);
  EXPECT_EQ(histogram.total(), 200u);
  EXPECT_DOUBLE_EQ(histogram.quantile(0.25), 0.5 / 256.0);    // half-way through bin 0
  EXPECT_DOUBLE_EQ(histogram.quantile(0.75), 128.5 / 256.0);  // half-way through bin 128
  EXPECT_DOUBLE_EQ(IntensityHistogram{}.quantile(0.5), 0.0);
}

}  // namespace
}  // namespace echoslice::reconstruction
