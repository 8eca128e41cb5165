#include "echoslice/filter/streamline_filter.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <numbers>
#include <thread>

#if defined(__x86_64__)
#include <immintrin.h>
#endif

#include <fmt/format.h>

#include "row_parallel.hpp"
#include "streamline_walk.hpp"

namespace echoslice::filter {

namespace {

using detail::Vec2f;

// The kernels are built twice, for AVX2 and for baseline x86-64, and the loader picks one
// per machine; both perform the same IEEE operations (no contraction into FMA: ISO C++
// mode), so results do not depend on the choice. Not under ThreadSanitizer: the loader runs
// the clones' resolver before the sanitizer's runtime is set up, and the program crashes.
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && !defined(__SANITIZE_THREAD__)
#define ECHOSLICE_FILTER_KERNEL __attribute__((target_clones("avx2", "default")))
#else
#define ECHOSLICE_FILTER_KERNEL
#endif

// Buffers reused between calls on a thread: fresh multi-megabyte allocations page-fault on
// every scan (glibc hands them back to the kernel on free), which cost ~10 ms per scan.
struct Workspace {
  std::vector<float> padded;
  std::vector<std::uint16_t> index;
  std::vector<float> field;
};

Workspace& workspace() {
  thread_local Workspace buffers;
  return buffers;
}

std::uint32_t clamp_index(std::int64_t i, std::uint32_t size) {
  return static_cast<std::uint32_t>(std::clamp<std::int64_t>(i, 0, std::int64_t{size} - 1));
}

// `values` with `pad` pixels of edge replication on every side.
void pad_into(const float* values, std::uint32_t width, std::uint32_t height, std::uint32_t pad,
              std::vector<float>& out) {
  const std::uint32_t pw = width + 2 * pad;
  const std::uint32_t ph = height + 2 * pad;
  out.resize(std::size_t{pw} * ph);
  for (std::uint32_t y = 0; y < ph; ++y) {
    const float* src = values + std::size_t{clamp_index(std::int64_t{y} - pad, height)} * width;
    float* dst = out.data() + std::size_t{y} * pw;
    std::fill(dst, dst + pad, src[0]);
    std::copy(src, src + width, dst + pad);
    std::fill(dst + pad + width, dst + pw, src[width - 1]);
  }
}

std::uint32_t worker_count(std::uint32_t requested) {
  if (requested != 0) return requested;
  return std::max(1u, std::thread::hardware_concurrency());
}

struct Tap {
  std::int32_t offset;  // of the top-left bilinear neighbour, in padded-image elements
  float w00, w10, w01, w11;
};

// Σs and Σs² of one (direction, k) sample over a row. Restrict-qualified parameters (GCC
// ignores restrict on local pointers): without them the loop ran scalar behind an alias check.
[[gnu::always_inline]] inline void accumulate_tap(const float* __restrict p,
                                                  const float* __restrict q, Tap tap,
                                                  std::uint32_t width, float* __restrict s1,
                                                  float* __restrict s2) {
  for (std::uint32_t u = 0; u < width; ++u) {
    const float s = tap.w00 * p[u] + tap.w10 * p[u + 1] + tap.w01 * q[u] + tap.w11 * q[u + 1];
    s1[u] += s;
    s2[u] += s * s;
  }
}

// Stage 1 for rows [first, last): Paper E eq. 1 by rows, every direction's 2n + 1 samples
// accumulated for a whole row at a time (contiguous loads the compiler vectorises).
// `taps` holds, per direction, the samples k = −n..−1, 1..n; the centre sample is the pixel.
ECHOSLICE_FILTER_KERNEL
void direction_rows(const float* padded, std::uint32_t pw, std::uint32_t pad, std::uint32_t width,
                    std::uint32_t first, std::uint32_t last, const Tap* taps,
                    std::uint32_t directions, std::uint32_t samples, std::uint16_t* index) {
  std::vector<float> sum(width), sum_sq(width), best(width);
  std::vector<std::int32_t> best_j(width);
  const std::uint32_t taps_per_direction = 2 * samples;
  const float inverse_count = 1.0f / static_cast<float>(2 * samples + 1);
  for (std::uint32_t v = first; v < last; ++v) {
    std::fill(best.begin(), best.end(), std::numeric_limits<float>::infinity());
    std::fill(best_j.begin(), best_j.end(), 0);
    const float* row = padded + std::size_t{v + pad} * pw + pad;
    for (std::uint32_t j = 0; j < directions; ++j) {
      float* __restrict s1 = sum.data();
      float* __restrict s2 = sum_sq.data();
      for (std::uint32_t u = 0; u < width; ++u) {
        s1[u] = row[u];
        s2[u] = row[u] * row[u];
      }
      for (std::uint32_t k = 0; k < taps_per_direction; ++k) {
        const Tap tap = taps[std::size_t{j} * taps_per_direction + k];
        accumulate_tap(row + tap.offset, row + tap.offset + pw, tap, width, s1, s2);
      }
      // (Σs² − (Σs)²/N) is N·Var: the same order for every direction. Selects, not
      // branches: which direction wins is speckle, and mispredictions cost more than the sums.
      float* __restrict b = best.data();
      std::int32_t* __restrict bj = best_j.data();
      const auto jj = static_cast<std::int32_t>(j);
      for (std::uint32_t u = 0; u < width; ++u) {
        const float var = s2[u] - s1[u] * s1[u] * inverse_count;
        const bool better = var < b[u];
        b[u] = better ? var : b[u];
        bj[u] = better ? jj : bj[u];
      }
    }
    std::transform(best_j.begin(), best_j.end(), index + std::size_t{v} * width,
                   [](std::int32_t j) { return static_cast<std::uint16_t>(j); });
  }
}

// Stage 2 runs on kLanes pixels of a row at once: a streamline is a chain of dependent
// steps, and independent lanes let the core overlap them. Every lane performs exactly
// detail::streamline_mean's operations, in the same order.
constexpr std::uint32_t kLanes = 8;

struct Lanes {
  float x[kLanes];
  float y[kLanes];
};

struct PaddedPlanes {
  const float* values;  // the image, padded
  const float* field;   // the direction field, padded, (dx, dy) interleaved
  std::uint32_t pw;     // padded width
};

// Padded coordinates stay ≥ 0 (the pad exceeds the streamline's reach): truncation is floor.
[[gnu::always_inline]] inline float sample_padded(const PaddedPlanes& planes, float x, float y) {
  const auto ix = static_cast<std::int32_t>(x);
  const auto iy = static_cast<std::int32_t>(y);
  const float ax = x - static_cast<float>(ix);
  const float ay = y - static_cast<float>(iy);
  const float* p = planes.values + std::size_t(iy) * planes.pw + ix;
  return (1.0f - ax) * (1.0f - ay) * p[0] + ax * (1.0f - ay) * p[1] +
         (1.0f - ax) * ay * p[planes.pw] + ax * ay * p[planes.pw + 1];
}

[[gnu::always_inline]] inline void directions_at(const PaddedPlanes& planes, const Lanes& at,
                                                 const Lanes& reference, Lanes& out) {
  for (std::uint32_t l = 0; l < kLanes; ++l) {
    const auto ix = static_cast<std::int32_t>(at.x[l] + 0.5f);
    const auto iy = static_cast<std::int32_t>(at.y[l] + 0.5f);
    const float* d = planes.field + 2 * (std::size_t(iy) * planes.pw + ix);
    const Vec2f turned = detail::aligned(Vec2f{d[0], d[1]}, Vec2f{reference.x[l], reference.y[l]});
    out.x[l] = turned.x;
    out.y[l] = turned.y;
  }
}

[[gnu::always_inline]] inline void streamline_means(const PaddedPlanes& planes, const Lanes& seed,
                                                    const Lanes& d0, std::uint32_t m, float h,
                                                    float* out) {
  float sum[kLanes];
  for (std::uint32_t l = 0; l < kLanes; ++l) sum[l] = sample_padded(planes, seed.x[l], seed.y[l]);
  for (const float sign : {1.0f, -1.0f}) {
    Lanes p = seed;
    Lanes heading;
    for (std::uint32_t l = 0; l < kLanes; ++l) {
      heading.x[l] = sign * d0.x[l];
      heading.y[l] = sign * d0.y[l];
    }
    for (std::uint32_t i = 0; i < m; ++i) {
      Lanes k1, k2, k3, k4, at;
      directions_at(planes, p, heading, k1);
      for (std::uint32_t l = 0; l < kLanes; ++l) {
        at.x[l] = p.x[l] + 0.5f * h * k1.x[l];
        at.y[l] = p.y[l] + 0.5f * h * k1.y[l];
      }
      directions_at(planes, at, k1, k2);
      for (std::uint32_t l = 0; l < kLanes; ++l) {
        at.x[l] = p.x[l] + 0.5f * h * k2.x[l];
        at.y[l] = p.y[l] + 0.5f * h * k2.y[l];
      }
      directions_at(planes, at, k2, k3);
      for (std::uint32_t l = 0; l < kLanes; ++l) {
        at.x[l] = p.x[l] + h * k3.x[l];
        at.y[l] = p.y[l] + h * k3.y[l];
      }
      directions_at(planes, at, k3, k4);
      for (std::uint32_t l = 0; l < kLanes; ++l) {
        const float dx = (k1.x[l] + 2.0f * k2.x[l] + 2.0f * k3.x[l] + k4.x[l]) * (1.0f / 6.0f);
        const float dy = (k1.y[l] + 2.0f * k2.y[l] + 2.0f * k3.y[l] + k4.y[l]) * (1.0f / 6.0f);
        p.x[l] += h * dx;
        p.y[l] += h * dy;
        if (dx * dx + dy * dy > 1e-12f) {
          heading.x[l] = dx;
          heading.y[l] = dy;
        }
        sum[l] += sample_padded(planes, p.x[l], p.y[l]);
      }
    }
  }
  for (std::uint32_t l = 0; l < kLanes; ++l) out[l] = sum[l] / static_cast<float>(2 * m + 1);
}

// Stage 2 for rows [first, last).
void streamline_rows(const PaddedPlanes& planes, std::uint32_t pad, std::uint32_t width,
                     std::uint32_t first, std::uint32_t last, std::uint32_t m, float h,
                     float* out) {
  for (std::uint32_t v = first; v < last; ++v) {
    for (std::uint32_t u0 = 0; u0 < width; u0 += kLanes) {
      // A row's lanes past its end repeat its last pixel and are dropped.
      Lanes seed, d0;
      for (std::uint32_t l = 0; l < kLanes; ++l) {
        const std::uint32_t u = std::min(u0 + l, width - 1);
        seed.x[l] = static_cast<float>(u + pad);
        seed.y[l] = static_cast<float>(v + pad);
        const float* d = planes.field + 2 * (std::size_t{v + pad} * planes.pw + u + pad);
        d0.x[l] = d[0];
        d0.y[l] = d[1];
      }
      float means[kLanes];
      streamline_means(planes, seed, d0, m, h, means);
      const std::uint32_t count = std::min(kLanes, width - u0);
      std::copy(means, means + count, out + std::size_t{v} * width + u0);
    }
  }
}

#if defined(__x86_64__) && defined(__GNUC__)
#define ECHOSLICE_FILTER_AVX2 1
#define ECHOSLICE_AVX2_INLINE __attribute__((target("avx2"), always_inline)) inline

ECHOSLICE_AVX2_INLINE __m256 sample_avx2(const float* values, __m256i pw, __m256 x, __m256 y) {
  const __m256i one = _mm256_set1_epi32(1);
  const __m256 ones = _mm256_set1_ps(1.0f);
  const __m256i ix = _mm256_cvttps_epi32(x);
  const __m256i iy = _mm256_cvttps_epi32(y);
  const __m256 ax = _mm256_sub_ps(x, _mm256_cvtepi32_ps(ix));
  const __m256 ay = _mm256_sub_ps(y, _mm256_cvtepi32_ps(iy));
  const __m256i i00 = _mm256_add_epi32(_mm256_mullo_epi32(iy, pw), ix);
  const __m256i i01 = _mm256_add_epi32(i00, pw);
  const __m256 p00 = _mm256_i32gather_ps(values, i00, 4);
  const __m256 p10 = _mm256_i32gather_ps(values, _mm256_add_epi32(i00, one), 4);
  const __m256 p01 = _mm256_i32gather_ps(values, i01, 4);
  const __m256 p11 = _mm256_i32gather_ps(values, _mm256_add_epi32(i01, one), 4);
  const __m256 bx = _mm256_sub_ps(ones, ax);
  const __m256 by = _mm256_sub_ps(ones, ay);
  __m256 s = _mm256_mul_ps(_mm256_mul_ps(bx, by), p00);
  s = _mm256_add_ps(s, _mm256_mul_ps(_mm256_mul_ps(ax, by), p10));
  s = _mm256_add_ps(s, _mm256_mul_ps(_mm256_mul_ps(bx, ay), p01));
  return _mm256_add_ps(s, _mm256_mul_ps(_mm256_mul_ps(ax, ay), p11));
}

ECHOSLICE_AVX2_INLINE void direction_avx2(const float* field, __m256i pw, __m256 x, __m256 y,
                                          __m256 rx, __m256 ry, __m256& ox, __m256& oy) {
  const __m256 half = _mm256_set1_ps(0.5f);
  const __m256 ones = _mm256_set1_ps(1.0f);
  const __m256i ix = _mm256_cvttps_epi32(_mm256_add_ps(x, half));
  const __m256i iy = _mm256_cvttps_epi32(_mm256_add_ps(y, half));
  const __m256i i = _mm256_slli_epi32(_mm256_add_epi32(_mm256_mullo_epi32(iy, pw), ix), 1);
  const __m256 dx = _mm256_i32gather_ps(field, i, 4);
  const __m256 dy = _mm256_i32gather_ps(field + 1, i, 4);
  const __m256 dot = _mm256_add_ps(_mm256_mul_ps(dx, rx), _mm256_mul_ps(dy, ry));
  const __m256 sign = _mm256_blendv_ps(ones, _mm256_set1_ps(-1.0f),
                                       _mm256_cmp_ps(dot, _mm256_setzero_ps(), _CMP_LT_OQ));
  ox = _mm256_mul_ps(sign, dx);
  oy = _mm256_mul_ps(sign, dy);
}

// Stage 2 for rows [first, last) with AVX2 gathers, 8 lanes per instruction: the same IEEE
// operations in the same order as streamline_rows (checked bit for bit by the tests'
// thread-count and fast-versus-plain comparisons on machines with and without AVX2).
__attribute__((target("avx2"))) void streamline_rows_avx2(const PaddedPlanes& planes,
                                                          std::uint32_t pad, std::uint32_t width,
                                                          std::uint32_t first, std::uint32_t last,
                                                          std::uint32_t m, float h, float* out) {
  static_assert(kLanes == 8);
  const float* values = planes.values;
  const float* field = planes.field;
  const __m256i pw = _mm256_set1_epi32(static_cast<std::int32_t>(planes.pw));
  const __m256 half_h = _mm256_set1_ps(0.5f * h);
  const __m256 hv = _mm256_set1_ps(h);
  const __m256 two = _mm256_set1_ps(2.0f);
  const __m256 sixth = _mm256_set1_ps(1.0f / 6.0f);
  const __m256 tiny = _mm256_set1_ps(1e-12f);
  const __m256 count = _mm256_set1_ps(static_cast<float>(2 * m + 1));

  for (std::uint32_t v = first; v < last; ++v) {
    for (std::uint32_t u0 = 0; u0 < width; u0 += kLanes) {
      alignas(32) float seed_x[kLanes], d0_x[kLanes], d0_y[kLanes];
      for (std::uint32_t l = 0; l < kLanes; ++l) {
        const std::uint32_t u = std::min(u0 + l, width - 1);
        seed_x[l] = static_cast<float>(u + pad);
        const float* d = field + 2 * (std::size_t{v + pad} * planes.pw + u + pad);
        d0_x[l] = d[0];
        d0_y[l] = d[1];
      }
      const __m256 sx = _mm256_load_ps(seed_x);
      const __m256 sy = _mm256_set1_ps(static_cast<float>(v + pad));
      __m256 sum = sample_avx2(values, pw, sx, sy);
      for (const float sign : {1.0f, -1.0f}) {
        const __m256 sv = _mm256_set1_ps(sign);
        __m256 px = sx, py = sy;
        __m256 hx = _mm256_mul_ps(sv, _mm256_load_ps(d0_x));
        __m256 hy = _mm256_mul_ps(sv, _mm256_load_ps(d0_y));
        for (std::uint32_t i = 0; i < m; ++i) {
          __m256 k1x, k1y, k2x, k2y, k3x, k3y, k4x, k4y;
          direction_avx2(field, pw, px, py, hx, hy, k1x, k1y);
          direction_avx2(field, pw, _mm256_add_ps(px, _mm256_mul_ps(half_h, k1x)),
                         _mm256_add_ps(py, _mm256_mul_ps(half_h, k1y)), k1x, k1y, k2x, k2y);
          direction_avx2(field, pw, _mm256_add_ps(px, _mm256_mul_ps(half_h, k2x)),
                         _mm256_add_ps(py, _mm256_mul_ps(half_h, k2y)), k2x, k2y, k3x, k3y);
          direction_avx2(field, pw, _mm256_add_ps(px, _mm256_mul_ps(hv, k3x)),
                         _mm256_add_ps(py, _mm256_mul_ps(hv, k3y)), k3x, k3y, k4x, k4y);
          const __m256 dx =
              _mm256_mul_ps(_mm256_add_ps(_mm256_add_ps(_mm256_add_ps(k1x, _mm256_mul_ps(two, k2x)),
                                                        _mm256_mul_ps(two, k3x)),
                                          k4x),
                            sixth);
          const __m256 dy =
              _mm256_mul_ps(_mm256_add_ps(_mm256_add_ps(_mm256_add_ps(k1y, _mm256_mul_ps(two, k2y)),
                                                        _mm256_mul_ps(two, k3y)),
                                          k4y),
                            sixth);
          px = _mm256_add_ps(px, _mm256_mul_ps(hv, dx));
          py = _mm256_add_ps(py, _mm256_mul_ps(hv, dy));
          const __m256 keep = _mm256_cmp_ps(
              _mm256_add_ps(_mm256_mul_ps(dx, dx), _mm256_mul_ps(dy, dy)), tiny, _CMP_GT_OQ);
          hx = _mm256_blendv_ps(hx, dx, keep);
          hy = _mm256_blendv_ps(hy, dy, keep);
          sum = _mm256_add_ps(sum, sample_avx2(values, pw, px, py));
        }
      }
      alignas(32) float means[kLanes];
      _mm256_store_ps(means, _mm256_div_ps(sum, count));
      const std::uint32_t n = std::min(kLanes, width - u0);
      std::copy(means, means + n, out + std::size_t{v} * width + u0);
    }
  }
}
#endif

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
    cos_.push_back(static_cast<float>(std::cos(angles_.back())));
    sin_.push_back(static_cast<float>(std::sin(angles_.back())));
  }
  // Stage 1 reaches n·Δ, stage 2 at most m·h (every RK4 step is an average of unit
  // vectors); bilinear sampling one pixel more.
  const double reach = std::max(params.samples * params.step_px, params.length * params.step_px);
  pad_ = static_cast<std::uint32_t>(std::ceil(reach)) + 2;
}

double StreamlineFilter::direction_angle_deg(std::uint32_t j) const {
  return angles_.at(j) * 180.0 / std::numbers::pi;
}

void StreamlineFilter::direction_indices(const FloatImage& image, const std::vector<float>& padded,
                                         std::uint16_t* index) const {
  const std::uint32_t pw = image.width + 2 * pad_;
  const auto n = static_cast<std::int32_t>(params_.samples);
  std::vector<Tap> taps;
  for (const double theta : angles_) {
    const double cx = std::cos(theta);
    const double cy = std::sin(theta);
    for (std::int32_t k = -n; k <= n; ++k) {
      if (k == 0) continue;
      const double x = k * params_.step_px * cx;
      const double y = k * params_.step_px * cy;
      const double fx = std::floor(x);
      const double fy = std::floor(y);
      const double ax = x - fx;
      const double ay = y - fy;
      taps.push_back({static_cast<std::int32_t>(fy) * static_cast<std::int32_t>(pw) +
                          static_cast<std::int32_t>(fx),
                      static_cast<float>((1 - ax) * (1 - ay)), static_cast<float>(ax * (1 - ay)),
                      static_cast<float>((1 - ax) * ay), static_cast<float>(ax * ay)});
    }
  }
  detail::for_row_ranges(image.height, worker_count(params_.threads),
                         [&](std::uint32_t first, std::uint32_t last) {
                           direction_rows(padded.data(), pw, pad_, image.width, first, last,
                                          taps.data(), direction_count(), params_.samples, index);
                         });
}

DirectionField StreamlineFilter::directions(const FloatImage& image) const {
  DirectionField field;
  field.width = image.width;
  field.height = image.height;
  const std::size_t pixels = image.values.size();
  field.index.resize(pixels);
  if (pixels == 0) return field;
  Workspace& buffers = workspace();
  pad_into(image.values.data(), image.width, image.height, pad_, buffers.padded);
  direction_indices(image, buffers.padded, field.index.data());
  for (const std::uint16_t j : field.index) {
    field.dx.push_back(cos_[j]);
    field.dy.push_back(sin_[j]);
  }
  return field;
}

FloatImage StreamlineFilter::apply(const FloatImage& image) const {
  FloatImage out(image.width, image.height);
  if (image.values.empty()) return out;
  const std::uint32_t width = image.width;
  const std::uint32_t height = image.height;
  const std::uint32_t pw = width + 2 * pad_;
  const std::uint32_t ph = height + 2 * pad_;

  Workspace& buffers = workspace();
  pad_into(image.values.data(), width, height, pad_, buffers.padded);
  buffers.index.resize(image.values.size());
  direction_indices(image, buffers.padded, buffers.index.data());

  // The field padded like the image, (dx, dy) interleaved: one cache line per lookup.
  buffers.field.resize(2 * std::size_t{pw} * ph);
  for (std::uint32_t y = 0; y < ph; ++y) {
    const std::uint16_t* row =
        buffers.index.data() + std::size_t{clamp_index(std::int64_t{y} - pad_, height)} * width;
    float* dst = buffers.field.data() + 2 * std::size_t{y} * pw;
    for (std::uint32_t x = 0; x < pw; ++x) {
      const std::uint16_t j = row[clamp_index(std::int64_t{x} - pad_, width)];
      dst[2 * x] = cos_[j];
      dst[2 * x + 1] = sin_[j];
    }
  }

  const PaddedPlanes planes{buffers.padded.data(), buffers.field.data(), pw};
  const auto h = static_cast<float>(params_.step_px);
#ifdef ECHOSLICE_FILTER_AVX2
  // ECHOSLICE_FILTER_NO_AVX2 forces the portable path (to compare the two).
  const bool avx2 =
      __builtin_cpu_supports("avx2") && std::getenv("ECHOSLICE_FILTER_NO_AVX2") == nullptr;
#endif
  detail::for_row_ranges(
      height, worker_count(params_.threads), [&](std::uint32_t first, std::uint32_t last) {
#ifdef ECHOSLICE_FILTER_AVX2
        if (avx2) {
          streamline_rows_avx2(planes, pad_, width, first, last, params_.length, h,
                               out.values.data());
          return;
        }
#endif
        streamline_rows(planes, pad_, width, first, last, params_.length, h, out.values.data());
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
