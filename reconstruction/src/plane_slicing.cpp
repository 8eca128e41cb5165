#include "echoslice/reconstruction/plane_slicing.hpp"

#include <algorithm>
#include <cmath>

#include <glm/geometric.hpp>

namespace echoslice::reconstruction {

const int kHexahedronEdges[12][2] = {
    {0, 1}, {1, 2}, {2, 3}, {3, 0},  // older face
    {4, 5}, {5, 6}, {6, 7}, {7, 4},  // newer face
    {0, 4}, {1, 5}, {2, 6}, {3, 7},  // sides
};

double SlicePlane::distance(const glm::dvec3& p) const { return glm::dot(normal, p) - offset; }

namespace {

SliceVertex at_vertex(const Hexahedron& h, int index) {
  const int corner = index % 4;
  return {vertex(h, index).world, h.older[corner].plane, h.newer[corner].plane,
          index < 4 ? 0.0 : 1.0};
}

SliceVertex lerp(const SliceVertex& a, const SliceVertex& b, double t) {
  return {a.world + t * (b.world - a.world), a.older_plane + t * (b.older_plane - a.older_plane),
          a.newer_plane + t * (b.newer_plane - a.newer_plane), a.w + t * (b.w - a.w)};
}

}  // namespace

std::vector<SliceVertex> slice_hexahedron(const Hexahedron& h, const SlicePlane& plane) {
  double distance[8];
  double extent = 0.0;
  for (int i = 0; i < 8; ++i) {
    distance[i] = plane.distance(vertex(h, i).world);
    extent = std::max(extent, glm::length(vertex(h, i).world - vertex(h, 0).world));
  }
  // Points closer than this to the plane are on it; coincident points closer than it merge.
  const double epsilon = 1e-9 * std::max(extent, 1e-3);

  std::vector<SliceVertex> points;
  for (int i = 0; i < 8; ++i) {
    if (std::abs(distance[i]) <= epsilon) points.push_back(at_vertex(h, i));
  }
  for (const auto& edge : kHexahedronEdges) {
    const double da = distance[edge[0]];
    const double db = distance[edge[1]];
    if (std::abs(da) <= epsilon || std::abs(db) <= epsilon || (da > 0.0) == (db > 0.0)) continue;
    points.push_back(lerp(at_vertex(h, edge[0]), at_vertex(h, edge[1]), da / (da - db)));
  }
  // Merge coincident points.
  std::vector<SliceVertex> unique;
  for (const SliceVertex& p : points) {
    const bool seen = std::any_of(unique.begin(), unique.end(), [&](const SliceVertex& q) {
      return glm::length(p.world - q.world) <= epsilon;
    });
    if (!seen) unique.push_back(p);
  }
  if (unique.size() < 3) return {};

  glm::dvec3 centroid(0.0);
  for (const SliceVertex& p : unique) centroid += p.world;
  centroid /= static_cast<double>(unique.size());
  const glm::dvec3 helper =
      std::abs(plane.normal.x) < 0.9 ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 1, 0);
  const glm::dvec3 u = glm::normalize(glm::cross(plane.normal, helper));
  const glm::dvec3 v = glm::cross(plane.normal, u);
  std::sort(unique.begin(), unique.end(), [&](const SliceVertex& a, const SliceVertex& b) {
    const glm::dvec3 da = a.world - centroid;
    const glm::dvec3 db = b.world - centroid;
    return std::atan2(glm::dot(da, v), glm::dot(da, u)) < std::atan2(glm::dot(db, v), glm::dot(db, u));
  });
  return unique;
}

}  // namespace echoslice::reconstruction
