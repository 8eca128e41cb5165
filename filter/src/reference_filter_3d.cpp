#include "echoslice/filter/reference_filter_3d.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <vector>

namespace echoslice::filter {

namespace {

using Vec3 = std::array<double, 3>;

std::uint32_t clamped(double index, std::uint32_t size) {
  return static_cast<std::uint32_t>(std::clamp(index, 0.0, static_cast<double>(size - 1)));
}

// Trilinear sampling with each neighbour's index clamped to the volume (edge replication).
double sample_clamped(const FloatVolume& volume, const Vec3& p) {
  const std::uint32_t size[3] = {volume.width, volume.height, volume.depth};
  std::uint32_t lo[3], hi[3];
  double a[3];
  for (std::size_t i = 0; i < 3; ++i) {
    const double f = std::floor(p[i]);
    a[i] = p[i] - f;
    lo[i] = clamped(f, size[i]);
    hi[i] = clamped(f + 1, size[i]);
  }
  double sum = 0.0;
  for (int c = 0; c < 8; ++c) {
    const std::uint32_t x = (c & 1) ? hi[0] : lo[0];
    const std::uint32_t y = (c & 2) ? hi[1] : lo[1];
    const std::uint32_t z = (c & 4) ? hi[2] : lo[2];
    const double w =
        ((c & 1) ? a[0] : 1 - a[0]) * ((c & 2) ? a[1] : 1 - a[1]) * ((c & 4) ? a[2] : 1 - a[2]);
    sum += w * volume.at(x, y, z);
  }
  return sum;
}

double dot(const Vec3& a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

}  // namespace

DirectionField3D reference_directions_3d(const FloatVolume& volume,
                                         const StreamlineFilter3DParams& params) {
  const std::vector<Vec3> directions = streamline_directions_3d(params.base.angle_step_deg);
  const auto n = static_cast<int>(params.base.samples);
  const double step = params.base.step_px;
  DirectionField3D field;
  field.width = volume.width;
  field.height = volume.height;
  field.depth = volume.depth;
  std::vector<double> samples(2 * params.base.samples + 1);
  for (std::uint32_t z = 0; z < volume.depth; ++z) {
    for (std::uint32_t y = 0; y < volume.height; ++y) {
      for (std::uint32_t x = 0; x < volume.width; ++x) {
        double best = std::numeric_limits<double>::infinity();
        std::size_t best_j = 0;
        for (std::size_t j = 0; j < directions.size(); ++j) {
          const Vec3& d = directions[j];
          for (int k = -n; k <= n; ++k) {
            // Steps in spacing units; positions in voxels.
            const Vec3 p{x + k * step * d[0] / params.spacing[0],
                         y + k * step * d[1] / params.spacing[1],
                         z + k * step * d[2] / params.spacing[2]};
            samples[static_cast<std::size_t>(k + n)] = sample_clamped(volume, p);
          }
          double mean = 0.0;
          for (const double s : samples) mean += s;
          mean /= static_cast<double>(samples.size());
          double variance = 0.0;
          for (const double s : samples) variance += (s - mean) * (s - mean);
          if (variance < best) {
            best = variance;
            best_j = j;
          }
        }
        field.index.push_back(static_cast<std::uint16_t>(best_j));
      }
    }
  }
  return field;
}

FloatVolume reference_streamline_filter_3d(const FloatVolume& volume,
                                           const StreamlineFilter3DParams& params) {
  // The field holds float directions (as in 2D): sin 30° is 0.49999999999999994 in double and
  // 0.5 in float, and a streamline position exactly halfway between voxels looks up a
  // different voxel with each; with the float values the walk agrees with the fast one.
  std::vector<Vec3> directions = streamline_directions_3d(params.base.angle_step_deg);
  for (Vec3& d : directions) {
    for (double& c : d) c = static_cast<double>(static_cast<float>(c));
  }
  const DirectionField3D field = reference_directions_3d(volume, params);
  const double h = params.base.step_px;
  const std::uint32_t m = params.base.length;
  // The direction of the voxel nearest to p, negated where it disagrees with `reference`.
  const auto direction_at = [&](const Vec3& p, const Vec3& reference) {
    const std::uint32_t x = clamped(std::floor(p[0] + 0.5), volume.width);
    const std::uint32_t y = clamped(std::floor(p[1] + 0.5), volume.height);
    const std::uint32_t z = clamped(std::floor(p[2] + 0.5), volume.depth);
    Vec3 d = directions[field.index[volume.index(x, y, z)]];
    if (dot(d, reference) < 0.0) d = {-d[0], -d[1], -d[2]};
    return d;
  };
  // p (voxels) moved by t along k (spacing units).
  const auto advance = [&](const Vec3& p, const Vec3& k, double t) {
    return Vec3{p[0] + t * k[0] / params.spacing[0], p[1] + t * k[1] / params.spacing[1],
                p[2] + t * k[2] / params.spacing[2]};
  };
  FloatVolume out(volume.width, volume.height, volume.depth);
  for (std::uint32_t z = 0; z < volume.depth; ++z) {
    for (std::uint32_t y = 0; y < volume.height; ++y) {
      for (std::uint32_t x = 0; x < volume.width; ++x) {
        const Vec3 seed{static_cast<double>(x), static_cast<double>(y), static_cast<double>(z)};
        const Vec3& d0 = directions[field.index[volume.index(x, y, z)]];
        double sum = sample_clamped(volume, seed);
        for (const double sign : {1.0, -1.0}) {
          Vec3 p = seed;
          Vec3 heading{sign * d0[0], sign * d0[1], sign * d0[2]};
          for (std::uint32_t i = 0; i < m; ++i) {
            const Vec3 k1 = direction_at(p, heading);
            const Vec3 k2 = direction_at(advance(p, k1, h / 2), k1);
            const Vec3 k3 = direction_at(advance(p, k2, h / 2), k2);
            const Vec3 k4 = direction_at(advance(p, k3, h), k3);
            Vec3 mean;
            for (std::size_t a = 0; a < 3; ++a) {
              mean[a] = (k1[a] + 2 * k2[a] + 2 * k3[a] + k4[a]) / 6;
            }
            p = advance(p, mean, h);
            const double length = std::sqrt(dot(mean, mean));
            if (length > 1e-6) heading = {mean[0] / length, mean[1] / length, mean[2] / length};
            sum += sample_clamped(volume, p);
          }
        }
        out.at(x, y, z) = static_cast<float>(sum / (2 * m + 1));
      }
    }
  }
  return out;
}

}  // namespace echoslice::filter
