#pragma once
// Lowest-variance streamline filtering of 2D scans (Paper E, E.3; docs/filtering.md).
// Stage 1: per pixel the direction whose 2n + 1 bilinear samples have the lowest variance
// (Paper E eq. 1). Stage 2: the mean of 2m + 1 samples along the RK4 streamline of that
// direction field, forward and backward from the pixel (Paper E eq. 2).

#include <cstdint>
#include <string>
#include <vector>

#include "echoslice/filter/float_image.hpp"
#include "echoslice/io/core/result.hpp"
#include "echoslice/io/core/scan.hpp"

namespace echoslice::filter {

struct StreamlineFilterParams {
  double angle_step_deg = 15.0;  // δ: directions θ_j = j·180°/K, K = ⌈180° / δ⌉
  std::uint32_t samples = 5;     // n: samples each way along a candidate direction
  std::uint32_t length = 5;      // m: RK4 steps each way along the streamline
  double step_px = 1.0;          // Δ (direction search) and h (RK4), in pixels
  std::uint32_t threads = 0;     // row-parallel workers; 0: std::thread::hardware_concurrency
};

// Empty when usable; otherwise the message names the parameter and the accepted range.
io::Status validate(const StreamlineFilterParams& params);

// Unit directions (dx, dy) per pixel, dy > 0 or (dy = 0, dx > 0): the sign Paper E fixes.
struct DirectionField {
  std::uint32_t width = 0;
  std::uint32_t height = 0;
  std::vector<float> dx;
  std::vector<float> dy;
  std::vector<std::uint16_t> index;  // j of the chosen direction θ_j
};

// The fast implementation: offsets and bilinear weights of every (direction, sample)
// precomputed once, the image padded by edge replication so that the row loops have no
// bounds checks, rows split among threads. Every output pixel is computed by the same
// operations whatever the thread count, so results are bit-identical across counts.
class StreamlineFilter {
 public:
  explicit StreamlineFilter(const StreamlineFilterParams& params);  // asserts validate()

  const StreamlineFilterParams& params() const { return params_; }
  std::uint32_t direction_count() const { return static_cast<std::uint32_t>(angles_.size()); }
  double direction_angle_deg(std::uint32_t j) const;  // θ_j, from +u towards +v

  // Stage 1 alone.
  DirectionField directions(const FloatImage& image) const;
  // Both stages. Samples outside the image take the nearest edge pixel's value.
  FloatImage apply(const FloatImage& image) const;
  // The scan filtered inside its valid rectangle (outside it is copied); size, format,
  // geometry, pose, valid extent unchanged. Fans are filtered in beam × range index space.
  io::Scan apply(const io::Scan& scan) const;

 private:
  // Stage 1 into `index` (width × height), from the image padded by pad_.
  void direction_indices(const FloatImage& image, const std::vector<float>& padded,
                         std::uint16_t* index) const;

  StreamlineFilterParams params_;
  std::vector<double> angles_;  // θ_j in radians
  std::vector<float> cos_;
  std::vector<float> sin_;
  std::uint32_t pad_ = 0;  // border that every sample position stays within
};

}  // namespace echoslice::filter
