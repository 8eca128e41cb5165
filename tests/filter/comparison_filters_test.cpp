// The classic filters of the comparison, and the phantom's measures, on hand-made images.

#include "echoslice/filter/comparison_filters.hpp"

#include <gtest/gtest.h>

#include "echoslice/filter/speckle_phantom.hpp"

namespace echoslice::filter {
namespace {

TEST(ComparisonFilters, MedianRemovesAnImpulseMeanSpreadsIt) {
  FloatImage image(9, 9, 0.25f);
  image.at(4, 4) = 1.0f;
  const FloatImage median = median_3x3(image);
  const FloatImage mean = mean_3x3(image);
  EXPECT_FLOAT_EQ(median.at(4, 4), 0.25f);
  EXPECT_FLOAT_EQ(mean.at(4, 4), (8 * 0.25f + 1.0f) / 9);
  EXPECT_FLOAT_EQ(mean.at(3, 3), (8 * 0.25f + 1.0f) / 9);
  EXPECT_FLOAT_EQ(mean.at(2, 2), 0.25f);
}

TEST(ComparisonFilters, BilateralKeepsAStrongStepAndConstants) {
  FloatImage image(12, 8, 0.2f);
  for (std::uint32_t v = 0; v < 8; ++v) {
    for (std::uint32_t u = 6; u < 12; ++u) image.at(u, v) = 0.8f;
  }
  const FloatImage out = bilateral(image);
  // A 0.6 step is 4σr: the other side weighs exp(−8) ≈ 3e-4 of a same-side pixel.
  EXPECT_NEAR(out.at(5, 4), 0.2f, 2e-3f);
  EXPECT_NEAR(out.at(6, 4), 0.8f, 2e-3f);
  EXPECT_NEAR(out.at(0, 0), 0.2f, 1e-6f);
}

TEST(SpecklePhantom, CleanSceneMeasuresNoShiftAndNoError) {
  const SpecklePhantom phantom = make_speckle_phantom(128, 96, 1);
  const BoundaryMeasures clean = measure_boundaries(phantom, phantom.clean);
  // Coverage sampling makes the integral edge estimate exact up to bilinear profile sampling
  // of the disc's curved rim (≲ 0.05 px).
  EXPECT_NEAR(clean.edge_shift_mean_px, 0.0, 0.05);
  EXPECT_LT(clean.edge_shift_rms_px, 0.1);
  EXPECT_EQ(clean.flat_rms, 0.0);
  EXPECT_EQ(clean.edge_band_rms, 0.0);
  const BoundaryMeasures noisy = measure_boundaries(phantom, phantom.noisy);
  // 4-look speckle: relative standard deviation 0.5 of levels 0.25…0.8.
  EXPECT_GT(noisy.flat_rms, 0.1);
}

}  // namespace
}  // namespace echoslice::filter
