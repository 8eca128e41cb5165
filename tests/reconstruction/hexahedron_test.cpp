// Hexahedra between paired scans, and the prism split of scans that intersect.

#include "echoslice/reconstruction/hexahedron.hpp"

#include <cmath>
#include <numbers>

#include <gtest/gtest.h>
#include <glm/gtc/matrix_transform.hpp>

#include "reference/scan_factory.hpp"

namespace echoslice::reconstruction {
namespace {

// A 10 × 10 cm scan of 1 cm pixels whose plane is vertical (plane y → down), rotated by
// `yaw` about the world z axis through `axis_x` on its plane's x axis, at time t.
io::Scan vertical_scan(double t, double yaw_rad, double axis_x = 0.0, double along_y = 0.0) {
  io::Scan scan = testing::make_scan(10, 10);
  scan.timestamp_s = t;
  scan.geometry = io::CartesianGeometry{{0.01, 0.01}, {-0.05, 0.0}};
  glm::dmat4 base(1.0);
  base[0] = glm::dvec4(1, 0, 0, 0);
  base[1] = glm::dvec4(0, 0, -1, 0);
  base[2] = glm::dvec4(0, 1, 0, 0);
  glm::dmat4 rotate = glm::translate(glm::dmat4(1.0), glm::dvec3(axis_x, along_y, 0.0)) *
                      glm::rotate(glm::dmat4(1.0), yaw_rad, glm::dvec3(0, 0, 1)) *
                      glm::translate(glm::dmat4(1.0), glm::dvec3(-axis_x, 0.0, 0.0));
  scan.pose = rotate * base;
  return scan;
}

TEST(Hexahedron, ProxyRectangleOfCartesianAndFanScans) {
  ScanStore store(2);
  store.insert(vertical_scan(1.0, 0.0));
  io::Scan fan_scan = testing::make_scan(45, 20);
  fan_scan.timestamp_s = 2.0;
  io::FanGeometry fan;
  fan.angle_start_deg = -70;
  fan.angle_stop_deg = 70;
  fan.range_start_m = 0;
  fan.range_stop_m = 100;
  fan_scan.geometry = fan;
  store.insert(fan_scan);
  const auto cartesian = proxy_rectangle(store.layer(0));
  EXPECT_NEAR(cartesian[0].x, -0.05, 1e-15);
  EXPECT_NEAR(cartesian[1].x, 0.05, 1e-15);
  EXPECT_NEAR(cartesian[1].y, 0.10, 1e-15);
  const auto sector = proxy_rectangle(store.layer(1));
  EXPECT_NEAR(sector[0].x, -100 * std::sin(70 * std::numbers::pi / 180), 1e-9);
  EXPECT_NEAR(sector[1].x, 100 * std::sin(70 * std::numbers::pi / 180), 1e-9);
  EXPECT_NEAR(sector[0].y, 0.0, 1e-12);
  EXPECT_NEAR(sector[1].y, 100.0, 1e-9);
}

TEST(Hexahedron, ParallelScansMakeOneBoxWithCorrespondingCorners) {
  ScanStore store(4);
  store.insert(vertical_scan(1.0, 0.0, 0.0, 0.0));
  store.insert(vertical_scan(2.0, 0.0, 0.0, 0.02));
  const auto build = build_hexahedra(store, pair_scans(store, 1));
  ASSERT_EQ(build.hexahedra.size(), 1u);
  const Hexahedron& h = build.hexahedra[0];
  EXPECT_FALSE(h.prism);
  for (int i = 0; i < 4; ++i) {
    const glm::dvec3 edge = h.newer[i].world - h.older[i].world;
    EXPECT_NEAR(edge.x, 0.0, 1e-15);
    EXPECT_NEAR(edge.y, 0.02, 1e-15);
    EXPECT_NEAR(edge.z, 0.0, 1e-15);
    EXPECT_EQ(h.older[i].plane, h.newer[i].plane);
  }
  EXPECT_EQ(build.unsplit_intersections, 0u);
}

TEST(Hexahedron, IntersectingScansSplitIntoTwoPrismsMeetingOnTheCommonLine) {
  // Two scans turned 20° apart about a vertical axis through x = 0.01 m: they cross along
  // that vertical line, as successive pings do in a turn tighter than the swath.
  ScanStore store(4);
  store.insert(vertical_scan(1.0, 0.0, 0.01));
  store.insert(vertical_scan(2.0, 20.0 * std::numbers::pi / 180.0, 0.01));
  const auto build = build_hexahedra(store, pair_scans(store, 1));
  ASSERT_EQ(build.hexahedra.size(), 2u);
  for (const Hexahedron& prism : build.hexahedra) {
    EXPECT_TRUE(prism.prism);
    int on_line = 0;
    for (int i = 0; i < 4; ++i) {
      // Collapsed face: corresponding corners on the line coincide in world space.
      if (glm::length(prism.newer[i].world - prism.older[i].world) < 1e-12) {
        ++on_line;
        EXPECT_NEAR(prism.older[i].world.x, 0.01, 1e-12);
        EXPECT_NEAR(prism.older[i].world.y, 0.0, 1e-12);
        // Each face knows the point in its own plane coordinates: x = 0.01 on both.
        EXPECT_NEAR(prism.older[i].plane.x, 0.01, 1e-12);
        EXPECT_NEAR(prism.newer[i].plane.x, 0.01, 1e-12);
      }
    }
    EXPECT_EQ(on_line, 2);
  }
  // The prisms keep opposite sides of both scans: together they cover each face once.
  const double width_a =
      std::abs(build.hexahedra[0].older[1].plane.x - build.hexahedra[0].older[0].plane.x) +
      std::abs(build.hexahedra[1].older[1].plane.x - build.hexahedra[1].older[0].plane.x);
  EXPECT_NEAR(width_a, 0.10, 1e-12);
}

TEST(Hexahedron, ScansThatCrossOnlyBeyondEachOthersExtentStayWhole) {
  // Turned about an axis 1 m away: the planes meet outside both 10 cm rectangles.
  ScanStore store(4);
  store.insert(vertical_scan(1.0, 0.0, 1.0));
  store.insert(vertical_scan(2.0, 0.02, 1.0));
  const auto build = build_hexahedra(store, pair_scans(store, 1));
  ASSERT_EQ(build.hexahedra.size(), 1u);
  EXPECT_FALSE(build.hexahedra[0].prism);
}

}  // namespace
}  // namespace echoslice::reconstruction
