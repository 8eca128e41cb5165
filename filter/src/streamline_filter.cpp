#include "echoslice/filter/streamline_filter.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <thread>

#include <fmt/format.h>

#include "row_parallel.hpp"
#include "streamline_walk.hpp"

namespace echoslice::filter {

namespace {

using detail::Vec2f;

// `image` with `pad` pixels of edge replication on every side.
std::vector<float> padded_copy(const std::vector<float>& values, std::uint32_t width,
                               std::uint32_t height, std::uint32_t pad) {
  const std::uint32_t pw = width + 2 * pad;
  const std::uint32_t ph = height + 2 * pad;
  std::vector<float> out(std::size_t{pw} * ph);
  for (std::uint32_t y = 0; y < ph; ++y) {
    const std::uint32_t sy =
        static_cast<std::uint32_t>(std::clamp<std::int64_t>(std::int64_t{y} - pad, 0, height - 1));
    const float* src = values.data() + std::size_t{sy} * width;
    float* dst = out.data() + std::size_t{y} * pw;
    std::fill(dst, dst + pad, src[0]);
    std::copy(src, src + width, dst + pad);
    std::fill(dst + pad + width, dst + pw, src[width - 1]);
  }
  return out;
}

std::uint32_t worker_count(std::uint32_t requested) {
  if (requested != 0) return requested;
  return std::max(1u, std::thread::hardware_concurrency());
}

}  // namespace

io::Status validate(const StreamlineFilterParams& params) {
  if (!(params.angle_step_deg > 0.0 && params.angle_step_deg <= 90.0)) {
    return io::Error{
        fmt::format("filter angle step {}° (must be in (0°, 90°])", params.angle_step_deg)};
  }
  if (params.samples < 1 || params.samples > 64) {
    return io::Error{fmt::format("filter samples n = {} (must be 1..64)", params.samples)};
  }
  if (params.length > 64) {
    return io::Error{fmt::format("filter length m = {} (must be 0..64)", params.length)};
  }
  if (!(params.step_px > 0.0 && params.step_px <= 8.0)) {
    return io::Error{fmt::format("filter step {} px (must be in (0, 8])", params.step_px)};
  }
  if (params.threads > 256) {
    return io::Error{fmt::format("filter threads {} (must be 0..256)", params.threads)};
  }
  return io::Success{};
}

StreamlineFilter::StreamlineFilter(const StreamlineFilterParams& params) : params_(params) {
  ECHOSLICE_ASSERT(validate(params).ok(), "StreamlineFilter: invalid parameters");
  const auto count = static_cast<std::uint32_t>(std::ceil(180.0 / params.angle_step_deg - 1e-9));
  for (std::uint32_t j = 0; j < count; ++j) {
    angles_.push_back(std::numbers::pi * j / count);
  }
  const double reach = std::max(params.samples * params.step_px, params.length * params.step_px);
  pad_ = static_cast<std::uint32_t>(std::ceil(reach)) + 2;
}

double StreamlineFilter::direction_angle_deg(std::uint32_t j) const {
  return angles_.at(j) * 180.0 / std::numbers::pi;
}

std::vector<StreamlineFilter::Tap> StreamlineFilter::taps_for(std::uint32_t padded_width) const {
  const auto n = static_cast<std::int32_t>(params_.samples);
  std::vector<Tap> taps;
  for (const double theta : angles_) {
    const double cx = std::cos(theta);
    const double cy = std::sin(theta);
    for (std::int32_t k = -n; k <= n; ++k) {
      const double x = k * params_.step_px * cx;
      const double y = k * params_.step_px * cy;
      const double fx = std::floor(x);
      const double fy = std::floor(y);
      const double ax = x - fx;
      const double ay = y - fy;
      taps.push_back({static_cast<std::int32_t>(fy) * static_cast<std::int32_t>(padded_width) +
                          static_cast<std::int32_t>(fx),
                      static_cast<float>((1 - ax) * (1 - ay)), static_cast<float>(ax * (1 - ay)),
                      static_cast<float>((1 - ax) * ay), static_cast<float>(ax * ay)});
    }
  }
  return taps;
}

DirectionField StreamlineFilter::directions(const FloatImage& image) const {
  DirectionField field;
  field.width = image.width;
  field.height = image.height;
  const std::size_t pixels = image.values.size();
  field.dx.resize(pixels);
  field.dy.resize(pixels);
  field.index.resize(pixels);
  if (pixels == 0) return field;

  const std::uint32_t pw = image.width + 2 * pad_;
  const std::vector<float> padded = padded_copy(image.values, image.width, image.height, pad_);
  const std::vector<Tap> taps = taps_for(pw);
  const std::uint32_t per_line = 2 * params_.samples + 1;
  const float inverse_count = 1.0f / static_cast<float>(per_line);
  std::vector<float> cos_table, sin_table;
  for (const double theta : angles_) {
    cos_table.push_back(static_cast<float>(std::cos(theta)));
    sin_table.push_back(static_cast<float>(std::sin(theta)));
  }
  const std::uint32_t width = image.width;

  detail::for_row_ranges(
      image.height, worker_count(params_.threads), [&](std::uint32_t first, std::uint32_t last) {
        std::vector<float> sum(width), sum_sq(width), best(width);
        std::vector<std::uint16_t> best_j(width);
        for (std::uint32_t v = first; v < last; ++v) {
          std::fill(best.begin(), best.end(), std::numeric_limits<float>::infinity());
          std::fill(best_j.begin(), best_j.end(), std::uint16_t{0});
          const float* row = padded.data() + std::size_t{v + pad_} * pw + pad_;
          for (std::uint32_t j = 0; j < angles_.size(); ++j) {
            float* __restrict s1 = sum.data();
            float* __restrict s2 = sum_sq.data();
            std::fill(s1, s1 + width, 0.0f);
            std::fill(s2, s2 + width, 0.0f);
            for (std::uint32_t k = 0; k < per_line; ++k) {
              const Tap tap = taps[std::size_t{j} * per_line + k];
              const float* __restrict p = row + tap.offset;
              const float* __restrict q = p + pw;
              for (std::uint32_t u = 0; u < width; ++u) {
                const float s =
                    tap.w00 * p[u] + tap.w10 * p[u + 1] + tap.w01 * q[u] + tap.w11 * q[u + 1];
                s1[u] += s;
                s2[u] += s * s;
              }
            }
            // Paper E eq. 1; (Σs² − (Σs)²/N) is N·Var, the same order for every direction.
            const auto jj = static_cast<std::uint16_t>(j);
            for (std::uint32_t u = 0; u < width; ++u) {
              const float var = s2[u] - s1[u] * s1[u] * inverse_count;
              if (var < best[u]) {
                best[u] = var;
                best_j[u] = jj;
              }
            }
          }
          const std::size_t out = std::size_t{v} * width;
          for (std::uint32_t u = 0; u < width; ++u) {
            field.index[out + u] = best_j[u];
            field.dx[out + u] = cos_table[best_j[u]];
            field.dy[out + u] = sin_table[best_j[u]];
          }
        }
      });
  return field;
}

FloatImage StreamlineFilter::apply(const FloatImage& image) const {
  FloatImage out(image.width, image.height);
  if (image.values.empty()) return out;
  const DirectionField field = directions(image);

  const std::uint32_t pad = pad_;
  const std::uint32_t pw = image.width + 2 * pad;
  const std::vector<float> padded = padded_copy(image.values, image.width, image.height, pad);
  const std::vector<float> fx = padded_copy(field.dx, image.width, image.height, pad);
  const std::vector<float> fy = padded_copy(field.dy, image.width, image.height, pad);
  const float* values = padded.data();
  const float* field_x = fx.data();
  const float* field_y = fy.data();

  // Padded coordinates stay ≥ 0 (pad exceeds the streamline's reach), so truncation is floor.
  const auto sample = [=](float x, float y) {
    const auto ix = static_cast<std::int32_t>(x);
    const auto iy = static_cast<std::int32_t>(y);
    const float ax = x - static_cast<float>(ix);
    const float ay = y - static_cast<float>(iy);
    const float* p = values + std::size_t(iy) * pw + ix;
    return (1.0f - ax) * (1.0f - ay) * p[0] + ax * (1.0f - ay) * p[1] + (1.0f - ax) * ay * p[pw] +
           ax * ay * p[pw + 1];
  };
  const auto direction = [=](float x, float y, Vec2f reference) {
    const auto ix = static_cast<std::int32_t>(x);
    const auto iy = static_cast<std::int32_t>(y);
    const std::size_t base = std::size_t(iy) * pw + ix;
    const std::size_t corners[4] = {base, base + 1, base + pw, base + pw + 1};
    return detail::aligned_direction(
        [&](int c) {
          return Vec2f{field_x[corners[c]], field_y[corners[c]]};
        },
        x - static_cast<float>(ix), y - static_cast<float>(iy), reference);
  };
  const std::uint32_t m = params_.length;
  const auto h = static_cast<float>(params_.step_px);
  const std::uint32_t width = image.width;

  detail::for_row_ranges(
      image.height, worker_count(params_.threads), [&](std::uint32_t first, std::uint32_t last) {
        for (std::uint32_t v = first; v < last; ++v) {
          for (std::uint32_t u = 0; u < width; ++u) {
            const std::size_t i = std::size_t{v} * width + u;
            out.values[i] =
                detail::streamline_mean(static_cast<float>(u + pad), static_cast<float>(v + pad),
                                        Vec2f{field.dx[i], field.dy[i]}, m, h, sample, direction);
          }
        }
      });
  return out;
}

io::Scan StreamlineFilter::apply(const io::Scan& scan) const {
  io::Scan out = scan;
  const io::PixelRect rect = scan.valid_rect();
  if (rect.width == 0 || rect.height == 0) return out;
  store_intensities(apply(intensities(scan, rect)), rect, out);
  return out;
}

}  // namespace echoslice::filter
