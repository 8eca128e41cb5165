#pragma once
// Lowest-variance streamline filtering of volumes (Paper E, E.3, in 3D; docs/filtering.md,
// "The 3D variant"). Stage 1: per voxel the direction, among those from rotations in the XY
// and XZ planes, whose 2n + 1 trilinear samples have the lowest variance (Paper E eq. 1).
// Stage 2: the mean of 2m + 1 trilinear samples along the RK4 streamline of that direction
// field, forward and backward from the voxel (Paper E eq. 2).

#include <array>
#include <cstdint>
#include <vector>

#include "echoslice/filter/streamline_filter.hpp"
#include "echoslice/io/core/result.hpp"

namespace echoslice::filter {

// A single-channel float volume; voxel (x, y, z) sits at the point (x, y, z).
struct FloatVolume {
  std::uint32_t width = 0;
  std::uint32_t height = 0;
  std::uint32_t depth = 0;
  std::vector<float> values;  // x fastest, then y, then z

  FloatVolume() = default;
  FloatVolume(std::uint32_t w, std::uint32_t h, std::uint32_t d, float fill = 0.0f)
      : width(w), height(h), depth(d), values(std::size_t{w} * h * d, fill) {}

  std::size_t index(std::uint32_t x, std::uint32_t y, std::uint32_t z) const {
    return (std::size_t{z} * height + y) * width + x;
  }
  float& at(std::uint32_t x, std::uint32_t y, std::uint32_t z) { return values[index(x, y, z)]; }
  float at(std::uint32_t x, std::uint32_t y, std::uint32_t z) const {
    return values[index(x, y, z)];
  }
};

struct StreamlineFilter3DParams {
  // δ, n, m, the step and threads as in 2D; the step is in the units of `spacing`.
  StreamlineFilterParams base;
  // Voxel size along x, y, z, in any unit (only ratios and the step matter). Directions are
  // unit vectors and steps lengths in these units; {1, 1, 1}: everything in voxels.
  std::array<double, 3> spacing{1.0, 1.0, 1.0};
};

// Empty when usable; otherwise the message names the parameter and the accepted range.
io::Status validate(const StreamlineFilter3DParams& params);

// The direction stage 1 chose per voxel, as an index into the filter's list.
struct DirectionField3D {
  std::uint32_t width = 0;
  std::uint32_t height = 0;
  std::uint32_t depth = 0;
  std::vector<std::uint16_t> index;  // into StreamlineFilter3D::direction(j)
};

// The fast implementation: the volume padded once by edge replication, trilinear offsets and
// weights of every (direction, sample) precomputed, stage 1 accumulated a row at a time; rows
// (y, z) split among threads. Every output voxel is computed by the same operations whatever
// the thread count: results are bit-identical across counts.
class StreamlineFilter3D {
 public:
  explicit StreamlineFilter3D(const StreamlineFilter3DParams& params);  // asserts validate()

  const StreamlineFilter3DParams& params() const { return params_; }
  // 2K − 1 directions for K = ⌈180° / δ⌉: (cos θ_j, sin θ_j, 0) for j = 0..K−1, then
  // (cos φ_j, 0, sin φ_j) for j = 1..K−1 (the x axis counted once); θ_j = φ_j = j·180°/K.
  std::uint32_t direction_count() const { return static_cast<std::uint32_t>(directions_.size()); }
  std::array<double, 3> direction(std::uint32_t j) const { return directions_.at(j); }

  // Stage 1 alone.
  DirectionField3D directions(const FloatVolume& volume) const;
  // Both stages. Samples outside the volume take the nearest edge voxel's value.
  FloatVolume apply(const FloatVolume& volume) const;

 private:
  StreamlineFilter3DParams params_;
  std::vector<std::array<double, 3>> directions_;
  std::uint32_t pad_ = 0;  // border that every sample position stays within, in voxels
};

// The same directions as StreamlineFilter3D, in the same order.
std::vector<std::array<double, 3>> streamline_directions_3d(double angle_step_deg);

}  // namespace echoslice::filter
