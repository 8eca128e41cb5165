#pragma once
// Stage 2 of the filter (Paper E, E.3.2), shared by the fast and the plain implementation,
// which differ in how they sample the image and the direction field.

#include <cmath>
#include <cstdint>

namespace echoslice::filter::detail {

struct Vec2f {
  float x;
  float y;
};

// The direction field is piecewise constant over pixel cells, one direction per pixel as the
// search produced it: the nearest pixel's direction, turned to agree with `reference` (x and
// −x are the same line). A bilinear field (the four neighbours turned and renormalised) made
// stage 2 2.1× slower (135 against 63 ms per 434 × 343 scan, one core, before AVX2) and
// smoothed flat speckle more (noise reduction 3.76× against 3.39× in `echoslice bench
// filter`) at the same boundary error (band rms 0.109 against 0.108).
[[gnu::always_inline]] inline Vec2f aligned(Vec2f d, Vec2f reference) {
  const float sign = d.x * reference.x + d.y * reference.y < 0.0f ? -1.0f : 1.0f;
  return {sign * d.x, sign * d.y};
}

// Paper E eq. 2: the mean of the sample at the seed and of m RK4 steps of length h forward
// along +d0 and m backward along −d0. Each field evaluation is turned towards the previous
// one (k2 towards k1, ..., the next step's k1 towards this step's direction), so the
// streamline never reverses where the field's sign convention flips.
template <class Sample, class Field>
inline float streamline_mean(float x0, float y0, Vec2f d0, std::uint32_t m, float h,
                             const Sample& sample, const Field& field) {
  float sum = sample(x0, y0);
  for (const float sign : {1.0f, -1.0f}) {
    float px = x0;
    float py = y0;
    Vec2f heading{sign * d0.x, sign * d0.y};
    for (std::uint32_t i = 0; i < m; ++i) {
      const Vec2f k1 = field(px, py, heading);
      const Vec2f k2 = field(px + 0.5f * h * k1.x, py + 0.5f * h * k1.y, k1);
      const Vec2f k3 = field(px + 0.5f * h * k2.x, py + 0.5f * h * k2.y, k2);
      const Vec2f k4 = field(px + h * k3.x, py + h * k3.y, k3);
      const float dx = (k1.x + 2.0f * k2.x + 2.0f * k3.x + k4.x) * (1.0f / 6.0f);
      const float dy = (k1.y + 2.0f * k2.y + 2.0f * k3.y + k4.y) * (1.0f / 6.0f);
      px += h * dx;
      py += h * dy;
      const float length2 = dx * dx + dy * dy;
      if (length2 > 1e-12f) {
        const float inverse = 1.0f / std::sqrt(length2);
        heading = {dx * inverse, dy * inverse};
      }
      sum += sample(px, py);
    }
  }
  return sum / static_cast<float>(2 * m + 1);
}

}  // namespace echoslice::filter::detail
