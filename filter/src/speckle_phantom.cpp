#include "echoslice/filter/speckle_phantom.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

#include "echoslice/io/core/assert.hpp"

namespace echoslice::filter {

namespace {

constexpr double kBackground = 0.25;
constexpr double kHalfPlane = 0.5;
constexpr double kDisc = 0.8;
constexpr double kProfileHalfLength_px = 6.0;  // R of the edge-position integral
constexpr double kProfileStep_px = 0.25;
constexpr double kBand_px = 2.0;
constexpr double kFlat_px = 8.0;

double radians(double degrees) { return degrees * std::numbers::pi / 180.0; }

// Signed distance to the straight edge, positive on the half-plane's side.
double edge_distance(const SpecklePhantom& p, double x, double y) {
  const double a = radians(p.edge_angle_deg);
  const double edge_x = p.edge_x_px + (y - 0.5 * (p.clean.height - 1)) * std::tan(a);
  return (x - edge_x) * std::cos(a);
}

double disc_distance(const SpecklePhantom& p, double x, double y) {
  return std::hypot(x - p.disc_centre_px[0], y - p.disc_centre_px[1]) - p.disc_radius_px;
}

// Pixel (u, v) covers [u − ½, u + ½] × [v − ½, v + ½]: the filters' coordinates.
double scene(const SpecklePhantom& p, double x, double y) {
  if (disc_distance(p, x, y) < 0.0) return kDisc;
  return edge_distance(p, x, y) > 0.0 ? kHalfPlane : kBackground;
}

double sample(const FloatImage& image, double x, double y) {
  x = std::clamp(x, 0.0, image.width - 1.0);
  y = std::clamp(y, 0.0, image.height - 1.0);
  const auto x0 = std::min(static_cast<std::uint32_t>(x), image.width - 2);
  const auto y0 = std::min(static_cast<std::uint32_t>(y), image.height - 2);
  const double ax = x - x0;
  const double ay = y - y0;
  return (1 - ax) * (1 - ay) * image.at(x0, y0) + ax * (1 - ay) * image.at(x0 + 1, y0) +
         (1 - ax) * ay * image.at(x0, y0 + 1) + ax * ay * image.at(x0 + 1, y0 + 1);
}

// Paper-free definition of an edge's position along a profile from level a to level b:
// for an ideal step at t = e, ∫_{−R}^{R} (p(t) − b)/(a − b) dt = e + R; blur symmetric about
// the edge leaves it unchanged, a shift moves it.
template <class Point>
double edge_position(const FloatImage& image, double a, double b, const Point& point) {
  double integral = 0.0;
  for (double t = -kProfileHalfLength_px + 0.5 * kProfileStep_px; t < kProfileHalfLength_px;
       t += kProfileStep_px) {
    const auto [x, y] = point(t);
    integral += (sample(image, x, y) - b) / (a - b) * kProfileStep_px;
  }
  return integral - kProfileHalfLength_px;
}

}  // namespace

SpecklePhantom make_speckle_phantom(std::uint32_t width, std::uint32_t height, std::uint64_t seed,
                                    double looks) {
  ECHOSLICE_ASSERT(width >= 64 && height >= 48, "make_speckle_phantom: image too small");
  SpecklePhantom p;
  p.clean = FloatImage(width, height);
  p.edge_x_px = 0.65 * width;
  p.disc_radius_px = 0.25 * std::min(width, height);
  p.disc_centre_px[0] = 0.25 * width;
  p.disc_centre_px[1] = 0.5 * (height - 1);
  constexpr int kSuper = 4;
  for (std::uint32_t v = 0; v < height; ++v) {
    for (std::uint32_t u = 0; u < width; ++u) {
      double sum = 0.0;
      for (int sy = 0; sy < kSuper; ++sy) {
        for (int sx = 0; sx < kSuper; ++sx) {
          sum += scene(p, u - 0.5 + (sx + 0.5) / kSuper, v - 0.5 + (sy + 0.5) / kSuper);
        }
      }
      p.clean.at(u, v) = static_cast<float>(sum / (kSuper * kSuper));
    }
  }
  p.noisy = p.clean;
  std::mt19937_64 random(seed);
  std::gamma_distribution<double> speckle(looks, 1.0 / looks);
  for (float& value : p.noisy.values) value = static_cast<float>(value * speckle(random));
  return p;
}

BoundaryMeasures measure_boundaries(const SpecklePhantom& p, const FloatImage& filtered) {
  std::vector<double> shifts;
  const double a = radians(p.edge_angle_deg);
  const double nx = std::cos(a);
  const double ny = -std::sin(a);
  const double margin = kProfileHalfLength_px + 2.0;
  for (std::uint32_t v = 0; v < p.clean.height; ++v) {
    const double y = v;
    if (y < margin || y > p.clean.height - 1 - margin) continue;
    const double x = p.edge_x_px + (y - 0.5 * (p.clean.height - 1)) * std::tan(a);
    if (x < margin || x > p.clean.width - 1 - margin) continue;
    shifts.push_back(edge_position(filtered, kBackground, kHalfPlane, [&](double t) {
      return std::pair{x + t * nx, y + t * ny};
    }));
  }
  for (int degree = 0; degree < 360; ++degree) {
    const double c = std::cos(radians(degree));
    const double s = std::sin(radians(degree));
    // Inside (t < 0) the disc's level, outside the background.
    shifts.push_back(edge_position(filtered, kDisc, kBackground, [&](double t) {
      const double r = p.disc_radius_px + t;
      return std::pair{p.disc_centre_px[0] + r * c, p.disc_centre_px[1] + r * s};
    }));
  }
  BoundaryMeasures m;
  for (const double shift : shifts) {
    m.edge_shift_mean_px += shift;
    m.edge_shift_rms_px += shift * shift;
  }
  m.edge_shift_mean_px /= static_cast<double>(shifts.size());
  m.edge_shift_rms_px = std::sqrt(m.edge_shift_rms_px / static_cast<double>(shifts.size()));

  double band = 0.0, flat = 0.0;
  std::size_t band_count = 0, flat_count = 0;
  for (std::uint32_t v = 0; v < p.clean.height; ++v) {
    for (std::uint32_t u = 0; u < p.clean.width; ++u) {
      const double d = std::min(std::abs(edge_distance(p, u, v)), std::abs(disc_distance(p, u, v)));
      const double border =
          std::min({double(u), double(v), p.clean.width - 1.0 - u, p.clean.height - 1.0 - v});
      const double error = filtered.at(u, v) - p.clean.at(u, v);
      if (border < kFlat_px) continue;
      if (d <= kBand_px) {
        band += error * error;
        ++band_count;
      } else if (d > kFlat_px) {
        flat += error * error;
        ++flat_count;
      }
    }
  }
  m.edge_band_rms = std::sqrt(band / static_cast<double>(std::max<std::size_t>(band_count, 1)));
  m.flat_rms = std::sqrt(flat / static_cast<double>(std::max<std::size_t>(flat_count, 1)));
  return m;
}

}  // namespace echoslice::filter
