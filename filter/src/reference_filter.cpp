#include "echoslice/filter/reference_filter.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <vector>

#include "streamline_walk.hpp"

namespace echoslice::filter {

namespace {

using detail::Vec2f;

std::uint32_t clamped(double index, std::uint32_t size) {
  return static_cast<std::uint32_t>(std::clamp(index, 0.0, static_cast<double>(size - 1)));
}

// Bilinear sampling with each neighbour's index clamped to the image (GL's CLAMP_TO_EDGE).
float sample_clamped(const FloatImage& image, double x, double y) {
  const double fx = std::floor(x);
  const double fy = std::floor(y);
  const double ax = x - fx;
  const double ay = y - fy;
  const std::uint32_t x0 = clamped(fx, image.width);
  const std::uint32_t x1 = clamped(fx + 1, image.width);
  const std::uint32_t y0 = clamped(fy, image.height);
  const std::uint32_t y1 = clamped(fy + 1, image.height);
  return static_cast<float>((1 - ax) * (1 - ay)) * image.at(x0, y0) +
         static_cast<float>(ax * (1 - ay)) * image.at(x1, y0) +
         static_cast<float>((1 - ax) * ay) * image.at(x0, y1) +
         static_cast<float>(ax * ay) * image.at(x1, y1);
}

std::uint32_t direction_count(const StreamlineFilterParams& params) {
  return static_cast<std::uint32_t>(std::ceil(180.0 / params.angle_step_deg - 1e-9));
}

}  // namespace

DirectionField reference_directions(const FloatImage& image, const StreamlineFilterParams& params) {
  DirectionField field;
  field.width = image.width;
  field.height = image.height;
  const std::uint32_t count = direction_count(params);
  const auto n = static_cast<int>(params.samples);
  std::vector<double> samples(2 * params.samples + 1);
  for (std::uint32_t v = 0; v < image.height; ++v) {
    for (std::uint32_t u = 0; u < image.width; ++u) {
      double best = std::numeric_limits<double>::infinity();
      std::uint32_t best_j = 0;
      for (std::uint32_t j = 0; j < count; ++j) {
        const double theta = std::numbers::pi * j / count;
        for (int k = -n; k <= n; ++k) {
          samples[static_cast<std::size_t>(k + n)] =
              sample_clamped(image, u + k * params.step_px * std::cos(theta),
                             v + k * params.step_px * std::sin(theta));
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
      const double theta = std::numbers::pi * best_j / count;
      field.index.push_back(static_cast<std::uint16_t>(best_j));
      field.dx.push_back(static_cast<float>(std::cos(theta)));
      field.dy.push_back(static_cast<float>(std::sin(theta)));
    }
  }
  return field;
}

FloatImage reference_streamline_filter(const FloatImage& image,
                                       const StreamlineFilterParams& params) {
  const DirectionField field = reference_directions(image, params);
  FloatImage out(image.width, image.height);
  const auto sample = [&](float x, float y) { return sample_clamped(image, x, y); };
  const auto direction = [&](float x, float y, Vec2f reference) {
    const std::uint32_t u = clamped(std::floor(x + 0.5f), image.width);
    const std::uint32_t v = clamped(std::floor(y + 0.5f), image.height);
    const std::size_t i = std::size_t{v} * image.width + u;
    return detail::aligned(Vec2f{field.dx[i], field.dy[i]}, reference);
  };
  for (std::uint32_t v = 0; v < image.height; ++v) {
    for (std::uint32_t u = 0; u < image.width; ++u) {
      const std::size_t i = std::size_t{v} * image.width + u;
      out.values[i] = detail::streamline_mean(
          static_cast<float>(u), static_cast<float>(v), Vec2f{field.dx[i], field.dy[i]},
          params.length, static_cast<float>(params.step_px), sample, direction);
    }
  }
  return out;
}

}  // namespace echoslice::filter
