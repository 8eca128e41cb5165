#include "echoslice/filter/comparison_filters.hpp"

#include <algorithm>
#include <array>
#include <cmath>

namespace echoslice::filter {

namespace {

float clamped_at(const FloatImage& image, std::int64_t u, std::int64_t v) {
  return image.at(static_cast<std::uint32_t>(std::clamp<std::int64_t>(u, 0, image.width - 1)),
                  static_cast<std::uint32_t>(std::clamp<std::int64_t>(v, 0, image.height - 1)));
}

}  // namespace

FloatImage median_3x3(const FloatImage& image) {
  FloatImage out(image.width, image.height);
  for (std::uint32_t v = 0; v < image.height; ++v) {
    for (std::uint32_t u = 0; u < image.width; ++u) {
      std::array<float, 9> window{};
      std::size_t i = 0;
      for (int dv = -1; dv <= 1; ++dv) {
        for (int du = -1; du <= 1; ++du)
          window[i++] = clamped_at(image, std::int64_t{u} + du, std::int64_t{v} + dv);
      }
      std::nth_element(window.begin(), window.begin() + 4, window.end());
      out.at(u, v) = window[4];
    }
  }
  return out;
}

FloatImage mean_3x3(const FloatImage& image) {
  FloatImage out(image.width, image.height);
  for (std::uint32_t v = 0; v < image.height; ++v) {
    for (std::uint32_t u = 0; u < image.width; ++u) {
      float sum = 0.0f;
      for (int dv = -1; dv <= 1; ++dv) {
        for (int du = -1; du <= 1; ++du)
          sum += clamped_at(image, std::int64_t{u} + du, std::int64_t{v} + dv);
      }
      out.at(u, v) = sum / 9.0f;
    }
  }
  return out;
}

FloatImage bilateral(const FloatImage& image, const BilateralParams& params) {
  FloatImage out(image.width, image.height);
  const double space = -0.5 / (params.sigma_space_px * params.sigma_space_px);
  const double range = -0.5 / (params.sigma_range * params.sigma_range);
  const int r = params.radius_px;
  for (std::uint32_t v = 0; v < image.height; ++v) {
    for (std::uint32_t u = 0; u < image.width; ++u) {
      const double centre = image.at(u, v);
      double sum = 0.0;
      double weights = 0.0;
      for (int dv = -r; dv <= r; ++dv) {
        for (int du = -r; du <= r; ++du) {
          const double value = clamped_at(image, std::int64_t{u} + du, std::int64_t{v} + dv);
          const double w =
              std::exp(space * (du * du + dv * dv) + range * (value - centre) * (value - centre));
          sum += w * value;
          weights += w;
        }
      }
      out.at(u, v) = static_cast<float>(sum / weights);
    }
  }
  return out;
}

}  // namespace echoslice::filter
