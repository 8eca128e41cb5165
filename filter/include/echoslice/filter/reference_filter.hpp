#pragma once
// The plain per-pixel implementation of the same filter, written for clarity: every sample
// position computed from scratch with trigonometry, clamped bilinear sampling, two-pass
// variance in double, one thread. It defines what the fast StreamlineFilter computes (the
// tests compare them) and is the baseline of `echoslice bench filter`'s speed-up.

#include "echoslice/filter/float_image.hpp"
#include "echoslice/filter/streamline_filter.hpp"

namespace echoslice::filter {

DirectionField reference_directions(const FloatImage& image, const StreamlineFilterParams& params);
FloatImage reference_streamline_filter(const FloatImage& image,
                                       const StreamlineFilterParams& params);

}  // namespace echoslice::filter
