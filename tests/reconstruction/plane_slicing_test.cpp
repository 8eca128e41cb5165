// Hexahedron–plane intersection against independent references: analytic sections of a box,
// and a brute-force clip of the hexahedron split into tetrahedra (each tetrahedron's section
// is convex and computed by plain edge clipping; their union must equal our polygon).

#include "echoslice/reconstruction/plane_slicing.hpp"

#include <cmath>
#include <random>

#include <gtest/gtest.h>
#include <glm/geometric.hpp>

namespace echoslice::reconstruction {
namespace {

Hexahedron hexahedron_from(const std::array<glm::dvec3, 8>& corners) {
  Hexahedron h;
  const std::array<glm::dvec2, 4> plane{glm::dvec2(0, 0), glm::dvec2(1, 0), glm::dvec2(1, 1),
                                        glm::dvec2(0, 1)};
  for (int i = 0; i < 4; ++i) {
    h.older[i] = {corners[i], plane[i]};
    h.newer[i] = {corners[i + 4], plane[i] * 2.0};  // distinct coordinates per face
  }
  return h;
}

// Unit box [0,1]³: older face at z = 0, newer face at z = 1.
Hexahedron unit_box() {
  return hexahedron_from({glm::dvec3(0, 0, 0),
                          {1, 0, 0},
                          {1, 1, 0},
                          {0, 1, 0},
                          {0, 0, 1},
                          {1, 0, 1},
                          {1, 1, 1},
                          {0, 1, 1}});
}

double polygon_area(const std::vector<glm::dvec3>& points, const glm::dvec3& normal) {
  glm::dvec3 sum(0.0);
  for (std::size_t i = 0; i < points.size(); ++i) {
    sum += glm::cross(points[i], points[(i + 1) % points.size()]);
  }
  return 0.5 * std::abs(glm::dot(sum, normal));
}

std::vector<glm::dvec3> worlds(const std::vector<SliceVertex>& vertices) {
  std::vector<glm::dvec3> out;
  for (const auto& v : vertices) out.push_back(v.world);
  return out;
}

// Area of the plane's section of the hexahedron computed as the sum over the 6 tetrahedra
// of the cube-like split along the diagonal 0–6 (valid for convex hexahedra).
double tetrahedral_section_area(const Hexahedron& h, const SlicePlane& plane) {
  static const int kTets[6][4] = {{0, 1, 2, 6}, {0, 2, 3, 6}, {0, 3, 7, 6},
                                  {0, 7, 4, 6}, {0, 4, 5, 6}, {0, 5, 1, 6}};
  double total = 0.0;
  for (const auto& tet : kTets) {
    std::vector<glm::dvec3> points;
    for (int a = 0; a < 4; ++a) {
      for (int b = a + 1; b < 4; ++b) {
        const glm::dvec3 pa = vertex(h, tet[a]).world;
        const glm::dvec3 pb = vertex(h, tet[b]).world;
        const double da = plane.distance(pa);
        const double db = plane.distance(pb);
        if ((da < 0) != (db < 0)) points.push_back(pa + (da / (da - db)) * (pb - pa));
      }
    }
    if (points.size() == 4) {
      // A quadrilateral section: order it by angle around its centroid.
      glm::dvec3 c = (points[0] + points[1] + points[2] + points[3]) / 4.0;
      const glm::dvec3 u = glm::normalize(points[0] - c);
      const glm::dvec3 v = glm::cross(plane.normal, u);
      std::sort(points.begin(), points.end(), [&](const glm::dvec3& p, const glm::dvec3& q) {
        return std::atan2(glm::dot(p - c, v), glm::dot(p - c, u)) <
               std::atan2(glm::dot(q - c, v), glm::dot(q - c, u));
      });
    }
    if (points.size() >= 3) total += polygon_area(points, plane.normal);
  }
  return total;
}

TEST(PlaneSlicing, AxisAlignedBoxGivesTheUnitSquareWithInterpolatedCoordinates) {
  const SlicePlane plane{{0, 0, 1}, 0.25};
  const auto polygon = slice_hexahedron(unit_box(), plane);
  ASSERT_EQ(polygon.size(), 4u);
  EXPECT_NEAR(polygon_area(worlds(polygon), plane.normal), 1.0, 1e-12);
  for (const SliceVertex& v : polygon) {
    EXPECT_NEAR(v.world.z, 0.25, 1e-12);
    EXPECT_NEAR(v.w, 0.25, 1e-12);  // a quarter of the way from the older face (eq. 2)
    EXPECT_EQ(v.newer_plane, v.older_plane * 2.0);
  }
}

TEST(PlaneSlicing, ObliquePlaneThroughTheBoxGivesAHexagon) {
  // The plane x + y + z = 1.5 cuts the unit cube in a regular hexagon of side √2/2.
  const SlicePlane plane{glm::normalize(glm::dvec3(1, 1, 1)), 1.5 / std::sqrt(3.0)};
  const auto polygon = slice_hexahedron(unit_box(), plane);
  ASSERT_EQ(polygon.size(), 6u);
  const double side = std::sqrt(2.0) / 2.0;
  EXPECT_NEAR(polygon_area(worlds(polygon), plane.normal), 1.5 * std::sqrt(3.0) * side * side,
              1e-12);
  for (std::size_t i = 0; i < 6; ++i) {  // convex order: consecutive points are neighbours
    EXPECT_NEAR(glm::length(polygon[i].world - polygon[(i + 1) % 6].world), side, 1e-12);
  }
}

TEST(PlaneSlicing, PlaneThroughAFaceAndThroughVerticesCountsEachPointOnce) {
  // z = 0 holds the whole older face: its 4 corners, edges lying in the plane.
  const auto face = slice_hexahedron(unit_box(), SlicePlane{{0, 0, 1}, 0.0});
  ASSERT_EQ(face.size(), 4u);
  EXPECT_NEAR(polygon_area(worlds(face), {0, 0, 1}), 1.0, 1e-12);
  // x + y = 1 passes through vertices 1, 3, 5, 7: a 1 × √2 rectangle, no duplicates.
  const SlicePlane diagonal{glm::normalize(glm::dvec3(1, 1, 0)), 1.0 / std::sqrt(2.0)};
  const auto through = slice_hexahedron(unit_box(), diagonal);
  ASSERT_EQ(through.size(), 4u);
  EXPECT_NEAR(polygon_area(worlds(through), diagonal.normal), std::sqrt(2.0), 1e-12);
  // Touching only an edge or a corner is no polygon.
  EXPECT_TRUE(slice_hexahedron(
                  unit_box(), SlicePlane{glm::normalize(glm::dvec3(1, 1, 0)), 2.0 / std::sqrt(2.0)})
                  .empty());
  EXPECT_TRUE(slice_hexahedron(unit_box(), SlicePlane{{0, 0, 1}, 2.0}).empty());
}

TEST(PlaneSlicing, ConvexHexahedraAgreeWithTheTetrahedralClip) {
  std::mt19937 random(7);
  std::uniform_real_distribution<double> jitter(-0.15, 0.15);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  int checked = 0;
  for (int trial = 0; trial < 200; ++trial) {
    // A frustum-like hexahedron: the newer face scaled and shifted, faces stay planar.
    const double s = 0.6 + 0.3 * (unit(random) + 1.0);
    const glm::dvec3 shift(jitter(random), jitter(random), 1.0);
    std::array<glm::dvec3, 8> c{glm::dvec3(0, 0, 0), {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
    for (int i = 0; i < 4; ++i) c[i + 4] = c[i] * glm::dvec3(s, s, 0) + shift;
    const Hexahedron h = hexahedron_from(c);
    const glm::dvec3 normal = glm::normalize(glm::dvec3(unit(random), unit(random), unit(random)));
    const double offset = glm::dot(normal, glm::dvec3(0.5, 0.5, 0.5)) + 0.4 * unit(random);
    const SlicePlane plane{normal, offset};
    const auto polygon = slice_hexahedron(h, plane);
    const double reference = tetrahedral_section_area(h, plane);
    EXPECT_NEAR(polygon.size() >= 3 ? polygon_area(worlds(polygon), normal) : 0.0, reference, 1e-9)
        << "trial " << trial;
    checked += reference > 0.0 ? 1 : 0;
  }
  EXPECT_GT(checked, 100);
}

TEST(PlaneSlicing, TwistedPairGivesASimplePolygonInsideTheHull) {
  // Non-parallel, twisted faces: the newer face turned 30° in its plane and tilted.
  const double a = 30.0 * 3.14159265358979 / 180.0;
  std::array<glm::dvec3, 8> c{
      glm::dvec3(-0.5, -0.5, 0), {0.5, -0.5, 0}, {0.5, 0.5, 0}, {-0.5, 0.5, 0}};
  for (int i = 0; i < 4; ++i) {
    const glm::dvec3 p = c[i];
    c[i + 4] = glm::dvec3(p.x * std::cos(a) - p.y * std::sin(a),
                          p.x * std::sin(a) + p.y * std::cos(a), 1.0 + 0.3 * p.x);
  }
  const Hexahedron h = hexahedron_from(c);
  const SlicePlane plane{glm::normalize(glm::dvec3(0.2, 0.1, 1.0)), 0.5};
  const auto polygon = slice_hexahedron(h, plane);
  ASSERT_GE(polygon.size(), 4u);
  // Ordered around the centroid: consecutive edges turn the same way (no bow-ties).
  double sign = 0.0;
  for (std::size_t i = 0; i < polygon.size(); ++i) {
    const glm::dvec3 e1 = polygon[(i + 1) % polygon.size()].world - polygon[i].world;
    const glm::dvec3 e2 =
        polygon[(i + 2) % polygon.size()].world - polygon[(i + 1) % polygon.size()].world;
    const double turn = glm::dot(glm::cross(e1, e2), plane.normal);
    if (sign == 0.0) sign = turn;
    EXPECT_GT(turn * sign, 0.0) << "vertex " << i;
  }
  for (const SliceVertex& v : polygon) {
    EXPECT_NEAR(plane.distance(v.world), 0.0, 1e-12);
    EXPECT_GE(v.w, 0.0);
    EXPECT_LE(v.w, 1.0);
  }
}

TEST(PlaneSlicing, CollapsedPrismFaceYieldsNoDuplicatePoints) {
  // A wedge: corners 0 and 3 of both faces coincide (the collapsed face on the line x = 0).
  const Hexahedron prism = hexahedron_from({glm::dvec3(0, 0, 0),
                                            {1, 0, 0},
                                            {1, 0, -1},
                                            {0, 0, -1},
                                            {0, 0, 0},
                                            {1, 0.5, 0},
                                            {1, 0.5, -1},
                                            {0, 0, -1}});
  const SlicePlane plane{{0, 0, 1}, -0.5};
  const auto polygon = slice_hexahedron(prism, plane);
  ASSERT_EQ(polygon.size(), 3u);  // a triangle: the collapsed edge contributes one point
  EXPECT_NEAR(polygon_area(worlds(polygon), plane.normal), 0.25, 1e-12);
}

}  // namespace
}  // namespace echoslice::reconstruction
