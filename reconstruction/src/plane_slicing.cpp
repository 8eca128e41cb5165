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

glm::dvec3 default_right(const SlicePlane& plane) {
  const glm::dvec3 helper =
      std::abs(plane.normal.x) < 0.9 ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 1, 0);
  return glm::normalize(glm::cross(plane.normal, helper));
}

std::vector<SliceVertex> slice_hexahedron(const Hexahedron& h, const SlicePlane& plane) {
  return slice_hexahedron(h, plane, default_right(plane));
}

std::vector<SliceVertex> slice_hexahedron(const Hexahedron& h, const SlicePlane& plane,
                                          const glm::dvec3& right) {
  double distance[8];
  double extent = 0.0;
  for (int i = 0; i < 8; ++i) {
    distance[i] = plane.distance(vertex(h, i).world);
    extent = std::max(extent, glm::length(vertex(h, i).world - vertex(h, 0).world));
  }
  // Points closer than this to the plane are on it.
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
  if (points.size() < 3) return {};

  // Andrew's monotone chain in the plane's 2D frame.
  const glm::dvec3 up = glm::cross(right, plane.normal);
  std::vector<glm::dvec2> xy(points.size());
  for (std::size_t k = 0; k < points.size(); ++k) {
    xy[k] = {glm::dot(points[k].world, right), glm::dot(points[k].world, up)};
  }
  std::vector<std::size_t> order(points.size());
  for (std::size_t k = 0; k < order.size(); ++k) order[k] = k;
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return xy[a].x < xy[b].x || (xy[a].x == xy[b].x && xy[a].y < xy[b].y);
  });
  auto cross = [&](std::size_t o, std::size_t a, std::size_t b) {
    return (xy[a].x - xy[o].x) * (xy[b].y - xy[o].y) - (xy[a].y - xy[o].y) * (xy[b].x - xy[o].x);
  };
  std::vector<std::size_t> hull;
  for (int pass = 0; pass < 2; ++pass) {  // lower hull left to right, upper right to left
    const std::size_t start = hull.size();
    for (std::size_t n = 0; n < order.size(); ++n) {
      const std::size_t k = pass == 0 ? order[n] : order[order.size() - 1 - n];
      while (hull.size() >= start + 2 && cross(hull[hull.size() - 2], hull.back(), k) <= 0.0) {
        hull.pop_back();
      }
      hull.push_back(k);
    }
    hull.pop_back();  // the last point starts the other chain
  }
  if (hull.size() < 3) return {};
  std::vector<SliceVertex> polygon;
  polygon.reserve(hull.size());
  for (std::size_t k : hull) polygon.push_back(points[k]);
  return polygon;
}

}  // namespace echoslice::reconstruction
