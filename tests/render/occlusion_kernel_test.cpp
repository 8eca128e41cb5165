// G_ε against a brute-force cone–plane intersection, and its weights' defining properties.

#include "echoslice/render/core/occlusion_kernel.hpp"

#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

namespace echoslice::render {
namespace {

constexpr double kDegree = std::numbers::pi / 180.0;

// The cone with its apex at the origin, axis (sin α, 0, cos α), half-angle θ, cut by the
// plane z = d: each generatrix (the axis turned by θ, then spun about the axis by φ) is
// followed to the plane. Returns the section's extent along x (from the apex's projection)
// and its half-width across.
struct BruteSection {
  double x_min = 1e300, x_max = -1e300, half_width = 0.0;
};
BruteSection brute_force(double alpha, double theta, double d) {
  const glm::dvec3 axis(std::sin(alpha), 0.0, std::cos(alpha));
  const glm::dvec3 u(std::cos(alpha), 0.0, -std::sin(alpha));  // ⟂ axis, in the xz plane
  const glm::dvec3 v(0.0, 1.0, 0.0);
  BruteSection s;
  constexpr int kSteps = 400000;
  for (int i = 0; i < kSteps; ++i) {
    const double phi = 2.0 * std::numbers::pi * i / kSteps;
    const glm::dvec3 g =
        std::cos(theta) * axis + std::sin(theta) * (std::cos(phi) * u + std::sin(phi) * v);
    const glm::dvec3 p = g * (d / g.z);
    s.x_min = std::min(s.x_min, p.x);
    s.x_max = std::max(s.x_max, p.x);
    s.half_width = std::max(s.half_width, std::abs(p.y));
  }
  return s;
}

TEST(OcclusionKernel, ConeSectionMatchesABruteForceIntersection) {
  for (double tilt : {0.0, 5.0, 25.0, 37.0, 60.0}) {
    for (double aperture : {5.0, 10.0, 25.0}) {
      if (tilt + aperture >= 89.0) continue;
      const double d = 1.7;
      const ConeSection s = cone_section(tilt * kDegree, aperture * kDegree, d);
      const BruteSection b = brute_force(tilt * kDegree, aperture * kDegree, d);
      SCOPED_TRACE(testing::Message() << "tilt " << tilt << "°, aperture " << aperture << "°");
      EXPECT_NEAR(s.semi_major, 0.5 * (b.x_max - b.x_min), 1e-4);
      EXPECT_NEAR(s.semi_minor, b.half_width, 1e-4);
      // The centre, from the apex's projection, and the axis' hit point O.
      EXPECT_NEAR(s.axis_offset + s.centre_offset, 0.5 * (b.x_max + b.x_min), 1e-4);
      EXPECT_NEAR(s.axis_offset, d * std::tan(tilt * kDegree), 1e-12);
      EXPECT_NEAR(s.axis_offset - s.a1, b.x_min, 1e-4);
      EXPECT_NEAR(s.axis_offset + s.a2, b.x_max, 1e-4);
    }
  }
}

TEST(OcclusionKernel, ZeroTiltIsTheHeadLightDisc) {
  const ConeSection s = cone_section(0.0, 10.0 * kDegree, 2.0);
  EXPECT_NEAR(s.semi_major, 2.0 * std::tan(10.0 * kDegree), 1e-12);
  EXPECT_NEAR(s.semi_minor, s.semi_major, 1e-12);
  EXPECT_NEAR(s.centre_offset, 0.0, 1e-12);
  Light light;
  light.tilt_deg = 0.0;
  const OcclusionKernel k = build_occlusion_kernel(light, 2.0, 7);
  glm::dvec2 mean(0.0);
  for (const KernelTap& tap : k.taps) mean += tap.weight * tap.offset;
  EXPECT_NEAR(glm::length(mean), 0.0, 1e-12);  // symmetric about the receiver
}

TEST(OcclusionKernel, WeightsFallFromTheAxisToTheBorder) {
  const ConeSection s = cone_section(30.0 * kDegree, 10.0 * kDegree, 1.0);
  for (Falloff falloff : {Falloff::Linear, Falloff::Gaussian}) {
    // 1 at O (x = |OC| from the centre), 0 beyond the ellipse, decreasing along the axis.
    EXPECT_NEAR(kernel_weight(s, falloff, s.centre_offset, 0.0), 1.0, 1e-9);
    EXPECT_EQ(kernel_weight(s, falloff, s.semi_major * 1.01, 0.0), 0.0);
    EXPECT_EQ(kernel_weight(s, falloff, 0.0, s.semi_minor * 1.01), 0.0);
    double previous = 2.0;
    for (double x = s.centre_offset; x > -s.semi_major; x -= 0.01 * s.semi_major) {
      const double w = kernel_weight(s, falloff, x, 0.0);
      EXPECT_LE(w, previous + 1e-12) << "x " << x;
      previous = w;
    }
  }
  // The linear fall-off reaches 0 at the border: W = 1 − k with k = 1 on the ellipse.
  EXPECT_NEAR(kernel_weight(s, Falloff::Linear, -s.semi_major, 0.0), 0.0, 1e-9);
  EXPECT_NEAR(kernel_weight(s, Falloff::Linear, s.semi_major, 0.0), 0.0, 1e-9);
  EXPECT_NEAR(kernel_weight(s, Falloff::Linear, 0.0, s.semi_minor), 0.0, 1e-9);
}

TEST(OcclusionKernel, TapsSumToOneAndLieTowardsTheLight) {
  for (double azimuth : {0.0, 12.0, 90.0, -135.0}) {
    Light light;
    light.tilt_deg = 30.0;
    light.aperture_deg = 10.0;
    light.azimuth_deg = azimuth;
    const OcclusionKernel k = build_occlusion_kernel(light, 1.5);
    double sum = 0.0;
    glm::dvec2 mean(0.0);
    for (const KernelTap& tap : k.taps) {
      sum += tap.weight;
      mean += tap.weight * tap.offset;
      EXPECT_GT(tap.weight, 0.0);
    }
    EXPECT_NEAR(sum, 1.0, 1e-12);
    // Azimuth counter-clockwise from image-up: 0 up, 90 left.
    const glm::dvec2 towards_light(-std::sin(azimuth * kDegree), std::cos(azimuth * kDegree));
    EXPECT_NEAR(glm::dot(k.major_axis, towards_light), 1.0, 1e-12);
    // The weighted centre lies towards the light, past d·tan(α − θ) and on the axis line.
    const double along = glm::dot(mean, towards_light);
    const double across = glm::dot(mean, glm::dvec2(-towards_light.y, towards_light.x));
    EXPECT_GT(along, 1.5 * std::tan(20.0 * kDegree)) << "azimuth " << azimuth;
    EXPECT_LT(along, 1.5 * std::tan(40.0 * kDegree)) << "azimuth " << azimuth;
    EXPECT_NEAR(across, 0.0, 1e-9) << "azimuth " << azimuth;
    // Every tap inside the ellipse.
    const ConeSection& s = k.section;
    const glm::dvec2 centre = (s.axis_offset + s.centre_offset) * k.major_axis;
    for (const KernelTap& tap : k.taps) {
      const glm::dvec2 r = tap.offset - centre;
      const double x = glm::dot(r, k.major_axis),
                   y = glm::dot(r, glm::dvec2(-k.major_axis.y, k.major_axis.x));
      EXPECT_LE(x * x / (s.semi_major * s.semi_major) + y * y / (s.semi_minor * s.semi_minor),
                1.0 + 1e-9);
    }
  }
}

TEST(OcclusionKernel, LightValidationNamesTheKeyAndTheRange) {
  Light light;
  EXPECT_TRUE(validate_light(light).ok());
  light.tilt_deg = 85.0;
  const io::Status grazing = validate_light(light);
  ASSERT_FALSE(grazing.ok());
  EXPECT_NE(grazing.error().message.find("light.tilt = 85"), std::string::npos);
  EXPECT_NE(grazing.error().message.find("[0°, 80°)"), std::string::npos)
      << grazing.error().message;
  light.tilt_deg = 150.0;  // behind the volume
  EXPECT_TRUE(validate_light(light).ok());
  EXPECT_TRUE(light_behind(light));
  EXPECT_DOUBLE_EQ(kernel_tilt_deg(light), 30.0);
  light.aperture_deg = 0.0;
  EXPECT_NE(validate_light(light).error().message.find("light.aperture"), std::string::npos);
  light.aperture_deg = 10.0;
  light.azimuth_deg = std::nan("");
  EXPECT_NE(validate_light(light).error().message.find("light.azimuth"), std::string::npos);
}

}  // namespace
}  // namespace echoslice::render
