#pragma once
// Intersection of a hexahedron with a slicing plane (Paper D, eqs. 1–2): each of the 12
// edges is cut, and each cut point and its texture coordinates are the same linear
// combination of the edge's end points. The side faces are generally not planar, so fixed
// edge-order tables could misorder the points; the polygon is the convex hull of the cut
// points instead (Andrew's monotone chain). For a convex hexahedron that is exactly its
// section; unlike ordering by angle around the centroid it stays a simple polygon when the
// points of a sliver are nearly collinear, where float and double would order them
// differently. This is the CPU statement of what the slicing geometry shader computes.

#include <vector>

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include "echoslice/reconstruction/hexahedron.hpp"

namespace echoslice::reconstruction {

struct SlicePlane {
  glm::dvec3 normal;  // unit
  double offset;      // the plane holds the points x with normal · x = offset
  double distance(const glm::dvec3& p) const;
};

// The 2D frame the hull is built in: x along `right` (unit, in the plane), y along
// right × normal. For view-aligned planes, eye-space x and y (right and up).
glm::dvec3 default_right(const SlicePlane& plane);

struct SliceVertex {
  glm::dvec3 world;
  // The point's counterparts on the two faces, each in its face's plane coordinates, and
  // how far it lies from the older face (0) to the newer one (1): r = older_r + w·span.
  glm::dvec2 older_plane;
  glm::dvec2 newer_plane;
  double w = 0.0;
};

// The convex polygon where `plane` cuts `hexahedron`, counter-clockwise in the frame of
// `right` from its lowest-x (then lowest-y) vertex; fewer than 3 vertices when it misses or
// only touches. Vertices on the plane count once; edges in the plane contribute their end
// points; coincident and collinear points (a prism's collapsed face) are dropped.
std::vector<SliceVertex> slice_hexahedron(const Hexahedron& hexahedron, const SlicePlane& plane);
std::vector<SliceVertex> slice_hexahedron(const Hexahedron& hexahedron, const SlicePlane& plane,
                                          const glm::dvec3& right);

// The 12 edges as vertex index pairs (0–3 older face, 4–7 newer face).
extern const int kHexahedronEdges[12][2];

}  // namespace echoslice::reconstruction
