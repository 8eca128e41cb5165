// Pixel → plane mapping of both geometries (docs/formats.md), and world bounding boxes
// against hand-computed values and brute-force sampling of the image area.

#include <cmath>
#include <numbers>

#include <gtest/gtest.h>
#include <glm/gtc/matrix_transform.hpp>

#include "echoslice/io/core/scan_bounds.hpp"
#include "echoslice/io/core/scan_geometry.hpp"
#include "reference/scan_factory.hpp"

namespace echoslice::io {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

FanGeometry fan(double start_deg, double stop_deg, double range_start, double range_stop) {
  FanGeometry g;
  g.angle_start_deg = start_deg;
  g.angle_stop_deg = stop_deg;
  g.range_start_m = range_start;
  g.range_stop_m = range_stop;
  return g;
}

TEST(ScanGeometry, CartesianPixelCentre) {
  const ScanGeometry g = CartesianGeometry{{0.25, 0.5}, {-50.0, 2.0}};
  const glm::dvec2 p = pixel_centre_on_plane(g, 400, 100, 3, 7);
  EXPECT_DOUBLE_EQ(p.x, -50.0 + 3.5 * 0.25);
  EXPECT_DOUBLE_EQ(p.y, 2.0 + 7.5 * 0.5);
}

TEST(ScanGeometry, FanPixelCentreOfMe70Fan) {
  // 45 beams over 140°: column 0 is centred at −70 + 0.5/45·140 = −68.444…°.
  const ScanGeometry g = fan(-70.0, 70.0, 0.0, 100.0);
  EXPECT_NEAR(beam_angle_deg(std::get<FanGeometry>(g), 45, 0), -68.4444444444, 1e-9);
  EXPECT_NEAR(beam_angle_deg(std::get<FanGeometry>(g), 45, 22), 0.0, 1e-12);
  // Row 9 of 200 samples over 0–100 m is at 4.75 m.
  const glm::dvec2 p = pixel_centre_on_plane(g, 45, 200, 0, 9);
  EXPECT_NEAR(p.x, 4.75 * std::sin(-68.4444444444 * kDeg), 1e-9);
  EXPECT_NEAR(p.y, 4.75 * std::cos(-68.4444444444 * kDeg), 1e-9);
  // The central beam points along +y, away from the transducer.
  const glm::dvec2 centre = pixel_centre_on_plane(g, 45, 200, 22, 199);
  EXPECT_NEAR(centre.x, 0.0, 1e-12);
  EXPECT_NEAR(centre.y, 99.75, 1e-12);
}

TEST(ScanGeometry, FanWithPerBeamAngles) {
  FanGeometry g = fan(0, 0, 1.0, 2.0);
  g.beam_angles_deg = {-40.0, -10.0, 0.0, 25.0};
  EXPECT_DOUBLE_EQ(beam_angle_deg(g, 4, 1), -10.0);
  EXPECT_DOUBLE_EQ(beam_angle_deg(g, 4, 3), 25.0);
  const auto edges = fan_edge_angles_deg(g);
  EXPECT_DOUBLE_EQ(edges[0], -55.0);  // half the first spacing (30°) beyond the first beam
  EXPECT_DOUBLE_EQ(edges[1], 37.5);
}

TEST(ScanBounds, CartesianCoversPixelAreasNotOnlyCentres) {
  Scan scan = testing::make_scan(8, 6);
  scan.geometry = CartesianGeometry{{1e-3, 1e-3}, {-4e-3, 0.0}};
  const Aabb box = world_bounds(scan);
  EXPECT_NEAR(box.min.x, -4e-3, 1e-15);
  EXPECT_NEAR(box.max.x, 4e-3, 1e-15);
  EXPECT_NEAR(box.min.y, 0.0, 1e-15);
  EXPECT_NEAR(box.max.y, 6e-3, 1e-15);
  EXPECT_EQ(box.min.z, 0.0);
  EXPECT_EQ(box.max.z, 0.0);
}

TEST(ScanBounds, CartesianValidExtentOnly) {
  Scan scan = testing::make_scan(8, 6);
  scan.valid_extent = PixelRect{2, 1, 3, 4};
  const Aabb box = world_bounds(scan);
  EXPECT_NEAR(box.min.x, 2e-3, 1e-15);
  EXPECT_NEAR(box.max.x, 5e-3, 1e-15);
  EXPECT_NEAR(box.min.y, 1e-3, 1e-15);
  EXPECT_NEAR(box.max.y, 5e-3, 1e-15);
}

TEST(ScanBounds, FanArcExtremeInsideTheAngleInterval) {
  // Identity pose: the far arc peaks at φ = 0 (y = 100), between the edge angles.
  Scan scan = testing::make_scan(45, 20);
  scan.geometry = fan(-70.0, 70.0, 10.0, 100.0);
  const Aabb box = world_bounds(scan);
  EXPECT_NEAR(box.max.y, 100.0, 1e-9);
  EXPECT_NEAR(box.min.y, 10.0 * std::cos(70.0 * kDeg), 1e-9);
  EXPECT_NEAR(box.min.x, -100.0 * std::sin(70.0 * kDeg), 1e-9);
  EXPECT_NEAR(box.max.x, 100.0 * std::sin(70.0 * kDeg), 1e-9);
}

TEST(ScanBounds, RotatedFanMatchesBruteForceSampling) {
  Scan scan = testing::make_scan(45, 20);
  scan.geometry = fan(-55.0, 70.0, 5.0, 80.0);
  glm::dmat4 pose = glm::translate(glm::dmat4(1.0), glm::dvec3(3.0, -7.0, -6.0));
  pose = glm::rotate(pose, 0.7, glm::normalize(glm::dvec3(0.3, 1.0, -0.4)));
  pose = glm::rotate(pose, -1.9, glm::dvec3(0.0, 0.0, 1.0));
  scan.pose = pose;
  const Aabb exact = world_bounds(scan);

  Aabb sampled;
  constexpr int kAngles = 4000;
  for (int i = 0; i <= kAngles; ++i) {
    const double phi = (-55.0 + 125.0 * i / kAngles) * kDeg;
    for (double rho : {5.0, 80.0}) {
      sampled.extend(glm::dvec3(pose * glm::dvec4(rho * std::sin(phi), rho * std::cos(phi), 0, 1)));
    }
  }
  // Sampling 125°/4000 apart misses an arc extreme by at most ρ(1 − cos(Δφ/2)) ≈ 1e-5 m.
  for (int k = 0; k < 3; ++k) {
    EXPECT_LE(exact.min[k], sampled.min[k] + 1e-12) << "axis " << k;
    EXPECT_GE(exact.max[k], sampled.max[k] - 1e-12) << "axis " << k;
    EXPECT_NEAR(exact.min[k], sampled.min[k], 2e-5) << "axis " << k;
    EXPECT_NEAR(exact.max[k], sampled.max[k], 2e-5) << "axis " << k;
  }
}

}  // namespace
}  // namespace echoslice::io
