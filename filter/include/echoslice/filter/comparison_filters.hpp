#pragma once
// The classic filters the streamline filter is compared with (Paper E, E.4; issue 11's
// evidence): 3 × 3 median, 3 × 3 mean, bilateral. Edges replicate the nearest pixel.

#include "echoslice/filter/float_image.hpp"

namespace echoslice::filter {

FloatImage median_3x3(const FloatImage& image);
FloatImage mean_3x3(const FloatImage& image);

struct BilateralParams {
  int radius_px = 3;
  double sigma_space_px = 1.5;
  double sigma_range = 0.15;  // in intensity units
};
// Tomasi & Manduchi's bilateral filter: weights exp(−d²/2σs²)·exp(−ΔI²/2σr²).
FloatImage bilateral(const FloatImage& image, const BilateralParams& params = {});

}  // namespace echoslice::filter
