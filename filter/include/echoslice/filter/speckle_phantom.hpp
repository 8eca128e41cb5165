#pragma once
// A synthetic scan with known boundaries under multiplicative speckle, and the measures that
// compare filters on it (edge displacement, noise reduction): `echoslice bench filter`'s
// evidence that the streamline filter keeps boundaries where classic filters move or blur.

#include <cstdint>
#include <vector>

#include "echoslice/filter/float_image.hpp"

namespace echoslice::filter {

// Background 0.25; the half-plane right of a straight edge tilted 20° from vertical at 0.5;
// a disc (radius a quarter of the smaller side) at 0.8 in the left half. `clean` is the
// scene with 4 × 4 supersampled pixel coverage; `noisy` multiplies every pixel by its own
// gamma-distributed factor of mean 1 and variance 1/looks (L-look speckle intensity).
struct SpecklePhantom {
  FloatImage clean;
  FloatImage noisy;
  double edge_angle_deg = 20.0;
  double edge_x_px = 0.0;  // edge position on the middle row
  double disc_centre_px[2] = {0.0, 0.0};
  double disc_radius_px = 0.0;
};

SpecklePhantom make_speckle_phantom(std::uint32_t width, std::uint32_t height, std::uint64_t seed,
                                    double looks = 4.0);

struct BoundaryMeasures {
  // Over profiles across the boundaries (rows across the straight edge, rays across the
  // disc's rim): the edge position ∫(p − b)/(a − b) dt − R of each profile p minus the true
  // one, in pixels; its mean (a systematic shift) and root mean square.
  double edge_shift_mean_px = 0.0;
  double edge_shift_rms_px = 0.0;
  // Root-mean-square error against the clean scene within 2 px of a boundary (blur) and in
  // flat regions more than 8 px from any boundary (residual noise).
  double edge_band_rms = 0.0;
  double flat_rms = 0.0;
};

BoundaryMeasures measure_boundaries(const SpecklePhantom& phantom, const FloatImage& filtered);

}  // namespace echoslice::filter
