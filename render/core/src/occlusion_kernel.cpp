#include "echoslice/render/core/occlusion_kernel.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <fmt/format.h>
#include <glm/gtc/matrix_transform.hpp>
#include <glm/matrix.hpp>

#include "echoslice/io/core/assert.hpp"

namespace echoslice::render {

namespace {

constexpr double kDegree = std::numbers::pi / 180.0;
constexpr double kGaussianSigma = 1.0 / 3.0;

}  // namespace

io::Status validate_light(const Light& light) {
  const double theta = light.aperture_deg;
  if (!std::isfinite(theta) || !(theta > 0.0) || !(theta < 45.0)) {
    return io::Error{fmt::format("light.aperture = {}: the cone's aperture θ must lie in (0°, 45°)",
                                 light.aperture_deg)};
  }
  const double tilt = light.tilt_deg;
  if (!std::isfinite(tilt) || tilt < 0.0 || tilt > 180.0 ||
      (tilt >= 90.0 - theta && tilt <= 90.0 + theta)) {
    return io::Error{fmt::format(
        "light.tilt = {}: with light.aperture = {} the tilt must lie in [0°, {}°) (light in "
        "front of the volume) or ({}°, 180°] (behind it); nearer 90° the cone's section with "
        "a slice is no longer an ellipse",
        light.tilt_deg, theta, 90.0 - theta, 90.0 + theta)};
  }
  if (!std::isfinite(light.azimuth_deg)) {
    return io::Error{
        fmt::format("light.azimuth = {}: must be a finite angle in degrees", light.azimuth_deg)};
  }
  return io::Success{};
}

bool light_behind(const Light& light) { return light.tilt_deg > 90.0; }

double kernel_tilt_deg(const Light& light) {
  return light_behind(light) ? 180.0 - light.tilt_deg : light.tilt_deg;
}

ConeSection cone_section(double alpha, double theta, double d) {
  ECHOSLICE_ASSERT(alpha >= 0.0 && theta > 0.0 && alpha + theta < std::numbers::pi / 2,
                   "the cone's section is an ellipse");
  ConeSection s;
  s.radius = d * std::tan(theta) / std::cos(alpha);  // eq. 2
  s.a1 = s.radius * std::sin(std::numbers::pi / 2 - theta) /
         std::sin(std::numbers::pi / 2 + theta - alpha);  // eq. 3
  s.a2 = s.radius * std::sin(std::numbers::pi / 2 + theta) /
         std::sin(std::numbers::pi / 2 - theta - alpha);  // eq. 4
  s.semi_major = 0.5 * (s.a1 + s.a2);                     // eq. 5
  s.centre_offset = 0.5 * std::abs(s.a2 - s.a1);
  const double d_prime = s.centre_offset * std::sin(alpha);  // eq. 6
  const double d_r = d_prime * std::tan(theta);              // eq. 7
  const double r_prime = s.radius + d_r;                     // eq. 8
  s.semi_minor = std::sqrt(r_prime * r_prime - s.centre_offset * s.centre_offset +
                           d_prime * d_prime);  // eq. 9
  s.axis_offset = d * std::tan(alpha);
  return s;
}

double kernel_weight(const ConeSection& s, Falloff falloff, double x, double y) {
  const double A2 = s.semi_major * s.semi_major;
  const double B2 = s.semi_minor * s.semi_minor;
  const double c = s.centre_offset;
  // k²(c²/A² − 1) + 2k·c·(x − c)/A² + (x − c)²/A² + y²/B² = 0, leading coefficient < 0.
  const double qa = c * c / A2 - 1.0;
  const double qb = 2.0 * c * (x - c) / A2;
  const double qc = (x - c) * (x - c) / A2 + y * y / B2;
  const double discriminant = std::max(qb * qb - 4.0 * qa * qc, 0.0);
  const double k = (-qb - std::sqrt(discriminant)) / (2.0 * qa);  // the larger root (qa < 0)
  if (!(k <= 1.0)) return 0.0;
  const double kk = std::max(k, 0.0);
  return falloff == Falloff::Linear ? 1.0 - kk
                                    : std::exp(-kk * kk / (2.0 * kGaussianSigma * kGaussianSigma));
}

OcclusionKernel build_occlusion_kernel(const Light& light, double distance, int taps_per_axis) {
  ECHOSLICE_ASSERT(distance > 0.0 && taps_per_axis >= 1, "a kernel has a slab distance and taps");
  OcclusionKernel kernel;
  kernel.distance = distance;
  kernel.section =
      cone_section(kernel_tilt_deg(light) * kDegree, light.aperture_deg * kDegree, distance);
  const double azimuth = light.azimuth_deg * kDegree;
  kernel.major_axis = {-std::sin(azimuth), std::cos(azimuth)};
  const glm::dvec2 across{-kernel.major_axis.y, kernel.major_axis.x};
  const ConeSection& s = kernel.section;
  // C lies beyond O along the light's image direction; the frame's x points from C to O.
  const glm::dvec2 centre = (s.axis_offset + s.centre_offset) * kernel.major_axis;
  double sum = 0.0;
  for (int j = 0; j < taps_per_axis; ++j) {
    for (int i = 0; i < taps_per_axis; ++i) {
      const double x = s.semi_major * (2.0 * (i + 0.5) / taps_per_axis - 1.0);
      const double y = s.semi_minor * (2.0 * (j + 0.5) / taps_per_axis - 1.0);
      const double w = kernel_weight(s, light.falloff, x, y);
      if (w <= 0.0) continue;
      kernel.taps.push_back({centre - x * kernel.major_axis + y * across, w});
      sum += w;
    }
  }
  ECHOSLICE_ASSERT(sum > 0.0, "the kernel's centre tap lies inside the ellipse");
  for (KernelTap& tap : kernel.taps) tap.weight /= sum;
  return kernel;
}

KernelMoments kernel_moments(const OcclusionKernel& kernel) {
  KernelMoments m;
  for (const KernelTap& tap : kernel.taps) m.mean += tap.weight * tap.offset;
  for (const KernelTap& tap : kernel.taps) {
    const glm::dvec2 r = tap.offset - m.mean;
    m.covariance += tap.weight * glm::outerProduct(r, r);
  }
  return m;
}

std::optional<std::array<double, 9>> covariance_stencil(const glm::dmat2& covariance) {
  const double a = covariance[0][0], b = covariance[1][1], c = covariance[0][1];
  const double ac = std::abs(c);
  if (!(a >= ac && b >= ac && a + b - ac <= 1.0)) return std::nullopt;
  std::array<double, 9> w{};
  auto at = [&](int dx, int dy) -> double& {
    return w[static_cast<std::size_t>((dy + 1) * 3 + dx + 1)];
  };
  at(-1, 0) = at(1, 0) = 0.5 * (a - ac);
  at(0, -1) = at(0, 1) = 0.5 * (b - ac);
  if (c >= 0.0) {
    at(-1, -1) = at(1, 1) = 0.5 * ac;
  } else {
    at(-1, 1) = at(1, -1) = 0.5 * ac;
  }
  at(0, 0) = 1.0 - a - b + ac;
  return w;
}

const char* falloff_name(Falloff falloff) {
  return falloff == Falloff::Linear ? "linear" : "gaussian";
}

}  // namespace echoslice::render
