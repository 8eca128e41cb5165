#include "echoslice/filter/streamline_filter_3d.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <numbers>
#include <thread>

#include <fmt/format.h>

#include "row_parallel.hpp"

namespace echoslice::filter {

namespace {

// The largest distance, in voxels, a sample may lie from its seed: bounds the padding.
constexpr double kMaxReachVoxels = 64.0;

struct Vec3f {
  float x;
  float y;
  float z;
};

std::uint32_t clamp_index(std::int64_t i, std::uint32_t size) {
  return static_cast<std::uint32_t>(std::clamp<std::int64_t>(i, 0, std::int64_t{size} - 1));
}

std::uint32_t worker_count(std::uint32_t requested) {
  if (requested != 0) return requested;
  return std::max(1u, std::thread::hardware_concurrency());
}

double min_spacing(const StreamlineFilter3DParams& params) {
  return std::min({params.spacing[0], params.spacing[1], params.spacing[2]});
}

// `values` (width × height × depth) with `pad` voxels of edge replication on every side.
template <class T>
std::vector<T> pad_volume(const std::vector<T>& values, std::uint32_t width, std::uint32_t height,
                          std::uint32_t depth, std::uint32_t pad) {
  const std::uint32_t pw = width + 2 * pad;
  const std::uint32_t ph = height + 2 * pad;
  const std::uint32_t pd = depth + 2 * pad;
  std::vector<T> out(std::size_t{pw} * ph * pd);
  for (std::uint32_t z = 0; z < pd; ++z) {
    const std::uint32_t sz = clamp_index(std::int64_t{z} - pad, depth);
    for (std::uint32_t y = 0; y < ph; ++y) {
      const std::uint32_t sy = clamp_index(std::int64_t{y} - pad, height);
      const T* src = values.data() + (std::size_t{sz} * height + sy) * width;
      T* dst = out.data() + (std::size_t{z} * ph + y) * pw;
      std::fill(dst, dst + pad, src[0]);
      std::copy(src, src + width, dst + pad);
      std::fill(dst + pad + width, dst + pw, src[width - 1]);
    }
  }
  return out;
}

struct Tap {
  std::ptrdiff_t offset;  // of the (floor) corner neighbour, in padded-volume elements
  float w[8];             // corner weights, bit 0: +x, bit 1: +y, bit 2: +z
};

// Σs and Σs² of one (direction, k) sample over a row of the padded volume.
void accumulate_tap(const float* __restrict p, std::ptrdiff_t pw, std::ptrdiff_t plane,
                    const Tap& tap, std::uint32_t width, float* __restrict s1,
                    float* __restrict s2) {
  const float* __restrict q = p + pw;
  const float* __restrict r = p + plane;
  const float* __restrict t = p + plane + pw;
  for (std::uint32_t u = 0; u < width; ++u) {
    const float s = tap.w[0] * p[u] + tap.w[1] * p[u + 1] + tap.w[2] * q[u] + tap.w[3] * q[u + 1] +
                    tap.w[4] * r[u] + tap.w[5] * r[u + 1] + tap.w[6] * t[u] + tap.w[7] * t[u + 1];
    s1[u] += s;
    s2[u] += s * s;
  }
}

}  // namespace

std::vector<std::array<double, 3>> streamline_directions_3d(double angle_step_deg) {
  const auto count = static_cast<std::uint32_t>(std::ceil(180.0 / angle_step_deg - 1e-9));
  std::vector<std::array<double, 3>> directions;
  for (std::uint32_t j = 0; j < count; ++j) {
    const double theta = std::numbers::pi * j / count;
    directions.push_back({std::cos(theta), std::sin(theta), 0.0});
  }
  // φ = 0 is the x axis, already listed.
  for (std::uint32_t j = 1; j < count; ++j) {
    const double phi = std::numbers::pi * j / count;
    directions.push_back({std::cos(phi), 0.0, std::sin(phi)});
  }
  return directions;
}

io::Status validate(const StreamlineFilter3DParams& params) {
  if (io::Status base = validate(params.base); !base.ok()) return base;
  // Direction indices are 16-bit: 2·⌈180/δ⌉ − 1 must fit.
  if (params.base.angle_step_deg < 0.1) {
    return io::Error{fmt::format("filter angle step {}° (must be in [0.1°, 90°] in 3D)",
                                 params.base.angle_step_deg)};
  }
  for (int axis = 0; axis < 3; ++axis) {
    const double s = params.spacing[static_cast<std::size_t>(axis)];
    if (!(std::isfinite(s) && s > 0.0)) {
      return io::Error{fmt::format("filter spacing[{}] = {} (must be finite and > 0)", axis, s)};
    }
  }
  const double reach =
      std::max(params.base.samples, params.base.length) * params.base.step_px / min_spacing(params);
  if (reach > kMaxReachVoxels) {
    return io::Error{fmt::format(
        "filter reach max(n, m)·step / min(spacing) = {:.3g} voxels (must be ≤ {}): the step is "
        "too long for the smallest voxel side",
        reach, kMaxReachVoxels)};
  }
  return io::Success{};
}

StreamlineFilter3D::StreamlineFilter3D(const StreamlineFilter3DParams& params)
    : params_(params), directions_(streamline_directions_3d(params.base.angle_step_deg)) {
  ECHOSLICE_ASSERT(validate(params).ok(), "StreamlineFilter3D: invalid parameters");
  // Stage 1 reaches n·Δ, stage 2 at most m·h (every RK4 step averages unit vectors), both
  // measured in spacing units: at most that over the smallest spacing in voxels; trilinear
  // sampling one voxel more.
  const double reach =
      std::max(params.base.samples, params.base.length) * params.base.step_px / min_spacing(params);
  pad_ = static_cast<std::uint32_t>(std::ceil(reach)) + 2;
}

DirectionField3D StreamlineFilter3D::directions(const FloatVolume& volume) const {
  ECHOSLICE_ASSERT(volume.values.size() == std::size_t{volume.width} * volume.height * volume.depth,
                   "StreamlineFilter3D: volume size and values disagree");
  DirectionField3D field;
  field.width = volume.width;
  field.height = volume.height;
  field.depth = volume.depth;
  field.index.resize(volume.values.size());
  if (volume.values.empty()) return field;

  const std::uint32_t pad = pad_;
  const std::vector<float> padded =
      pad_volume(volume.values, volume.width, volume.height, volume.depth, pad);
  const auto pw = std::ptrdiff_t{volume.width + 2 * pad};
  const auto plane = pw * std::ptrdiff_t{volume.height + 2 * pad};

  // Per (direction, k ≠ 0): the sample's corner offset and trilinear weights, relative to
  // the seed voxel. The centre sample (k = 0) is the voxel itself.
  const auto n = static_cast<std::int32_t>(params_.base.samples);
  std::vector<Tap> taps;
  for (const std::array<double, 3>& d : directions_) {
    for (std::int32_t k = -n; k <= n; ++k) {
      if (k == 0) continue;
      double frac[3];
      std::ptrdiff_t corner[3];
      for (std::size_t a = 0; a < 3; ++a) {
        const double x = k * params_.base.step_px * d[a] / params_.spacing[a];
        const double f = std::floor(x);
        frac[a] = x - f;
        corner[a] = static_cast<std::ptrdiff_t>(f);
      }
      Tap tap{corner[2] * plane + corner[1] * pw + corner[0], {}};
      for (int c = 0; c < 8; ++c) {
        const double wx = (c & 1) ? frac[0] : 1 - frac[0];
        const double wy = (c & 2) ? frac[1] : 1 - frac[1];
        const double wz = (c & 4) ? frac[2] : 1 - frac[2];
        tap.w[c] = static_cast<float>(wx * wy * wz);
      }
      taps.push_back(tap);
    }
  }

  const std::uint32_t width = volume.width;
  const std::uint32_t height = volume.height;
  const std::uint32_t count = direction_count();
  const std::uint32_t taps_per_direction = 2 * params_.base.samples;
  const float inverse_count = 1.0f / static_cast<float>(2 * params_.base.samples + 1);
  detail::for_row_ranges(
      height * volume.depth, worker_count(params_.base.threads),
      [&](std::uint32_t first, std::uint32_t last) {
        std::vector<float> sum(width), sum_sq(width), best(width);
        std::vector<std::uint16_t> best_j(width);
        for (std::uint32_t r = first; r < last; ++r) {
          const std::uint32_t y = r % height;
          const std::uint32_t z = r / height;
          const float* row = padded.data() + (z + pad) * plane + (y + pad) * pw + pad;
          std::fill(best.begin(), best.end(), std::numeric_limits<float>::infinity());
          std::fill(best_j.begin(), best_j.end(), std::uint16_t{0});
          for (std::uint32_t j = 0; j < count; ++j) {
            for (std::uint32_t u = 0; u < width; ++u) {
              sum[u] = row[u];
              sum_sq[u] = row[u] * row[u];
            }
            for (std::uint32_t k = 0; k < taps_per_direction; ++k) {
              const Tap& tap = taps[std::size_t{j} * taps_per_direction + k];
              accumulate_tap(row + tap.offset, pw, plane, tap, width, sum.data(), sum_sq.data());
            }
            // Σs² − (Σs)²/N is N·Var: the same scale for every direction; the first wins a tie.
            for (std::uint32_t u = 0; u < width; ++u) {
              const float var = sum_sq[u] - sum[u] * sum[u] * inverse_count;
              if (var < best[u]) {
                best[u] = var;
                best_j[u] = static_cast<std::uint16_t>(j);
              }
            }
          }
          std::copy(best_j.begin(), best_j.end(),
                    field.index.begin() + static_cast<std::ptrdiff_t>(volume.index(0, y, z)));
        }
      });
  return field;
}

FloatVolume StreamlineFilter3D::apply(const FloatVolume& volume) const {
  FloatVolume out(volume.width, volume.height, volume.depth);
  if (volume.values.empty()) return out;
  const DirectionField3D field = directions(volume);

  const std::uint32_t pad = pad_;
  const std::vector<float> values =
      pad_volume(volume.values, volume.width, volume.height, volume.depth, pad);
  // The field padded like the volume (edge replication: a streamline that leaves the volume
  // follows the edge voxel's direction, as the 2D filter does).
  const std::vector<std::uint16_t> index =
      pad_volume(field.index, volume.width, volume.height, volume.depth, pad);
  std::vector<Vec3f> table;
  for (const std::array<double, 3>& d : directions_) {
    table.push_back({static_cast<float>(d[0]), static_cast<float>(d[1]), static_cast<float>(d[2])});
  }
  const auto pw = std::size_t{volume.width + 2 * pad};
  const std::size_t plane = pw * (volume.height + 2 * pad);

  // Padded coordinates stay ≥ 0 (the pad exceeds every reach): truncation is floor.
  const auto sample = [&](Vec3f p) {
    const auto ix = static_cast<std::size_t>(p.x);
    const auto iy = static_cast<std::size_t>(p.y);
    const auto iz = static_cast<std::size_t>(p.z);
    const float ax = p.x - static_cast<float>(ix);
    const float ay = p.y - static_cast<float>(iy);
    const float az = p.z - static_cast<float>(iz);
    const float bx = 1.0f - ax;
    const float by = 1.0f - ay;
    const float bz = 1.0f - az;
    const float* v = values.data() + iz * plane + iy * pw + ix;
    const float* w = v + plane;
    return bz * (by * (bx * v[0] + ax * v[1]) + ay * (bx * v[pw] + ax * v[pw + 1])) +
           az * (by * (bx * w[0] + ax * w[1]) + ay * (bx * w[pw] + ax * w[pw + 1]));
  };
  // The nearest voxel's direction, turned to agree with `reference` (x and −x are one line).
  const auto direction_at = [&](Vec3f p, Vec3f reference) {
    const auto ix = static_cast<std::size_t>(p.x + 0.5f);
    const auto iy = static_cast<std::size_t>(p.y + 0.5f);
    const auto iz = static_cast<std::size_t>(p.z + 0.5f);
    const Vec3f d = table[index[iz * plane + iy * pw + ix]];
    const float sign =
        d.x * reference.x + d.y * reference.y + d.z * reference.z < 0.0f ? -1.0f : 1.0f;
    return Vec3f{sign * d.x, sign * d.y, sign * d.z};
  };
  const Vec3f inverse{static_cast<float>(1.0 / params_.spacing[0]),
                      static_cast<float>(1.0 / params_.spacing[1]),
                      static_cast<float>(1.0 / params_.spacing[2])};
  // p + t·k in voxel coordinates, k a direction in spacing units.
  const auto advance = [&](Vec3f p, Vec3f k, float t) {
    return Vec3f{p.x + t * k.x * inverse.x, p.y + t * k.y * inverse.y, p.z + t * k.z * inverse.z};
  };
  const auto h = static_cast<float>(params_.base.step_px);
  const std::uint32_t m = params_.base.length;
  const std::uint32_t width = volume.width;
  const std::uint32_t height = volume.height;

  detail::for_row_ranges(
      height * volume.depth, worker_count(params_.base.threads),
      [&](std::uint32_t first, std::uint32_t last) {
        for (std::uint32_t r = first; r < last; ++r) {
          const std::uint32_t y = r % height;
          const std::uint32_t z = r / height;
          for (std::uint32_t x = 0; x < width; ++x) {
            const Vec3f seed{static_cast<float>(x + pad), static_cast<float>(y + pad),
                             static_cast<float>(z + pad)};
            const Vec3f d0 = table[field.index[volume.index(x, y, z)]];
            // Paper E eq. 2, RK4 as in 2D (streamline_walk.hpp): each evaluation turned
            // towards the previous one, so the streamline never reverses.
            float sum = sample(seed);
            for (const float sign : {1.0f, -1.0f}) {
              Vec3f p = seed;
              Vec3f heading{sign * d0.x, sign * d0.y, sign * d0.z};
              for (std::uint32_t i = 0; i < m; ++i) {
                const Vec3f k1 = direction_at(p, heading);
                const Vec3f k2 = direction_at(advance(p, k1, 0.5f * h), k1);
                const Vec3f k3 = direction_at(advance(p, k2, 0.5f * h), k2);
                const Vec3f k4 = direction_at(advance(p, k3, h), k3);
                const Vec3f mean{(k1.x + 2.0f * k2.x + 2.0f * k3.x + k4.x) * (1.0f / 6.0f),
                                 (k1.y + 2.0f * k2.y + 2.0f * k3.y + k4.y) * (1.0f / 6.0f),
                                 (k1.z + 2.0f * k2.z + 2.0f * k3.z + k4.z) * (1.0f / 6.0f)};
                p = advance(p, mean, h);
                // Only the sign of a dot product uses the heading: no need to normalise.
                if (mean.x * mean.x + mean.y * mean.y + mean.z * mean.z > 1e-12f) heading = mean;
                sum += sample(p);
              }
            }
            out.values[volume.index(x, y, z)] = sum / static_cast<float>(2 * m + 1);
          }
        }
      });
  return out;
}

}  // namespace echoslice::filter
