#pragma once
// World-space extent of scans.

#include <limits>

#include <glm/vec3.hpp>

#include "echoslice/io/scan.hpp"

namespace echoslice::io {

struct Aabb {
  glm::dvec3 min{std::numeric_limits<double>::infinity()};
  glm::dvec3 max{-std::numeric_limits<double>::infinity()};

  bool empty() const { return !(min.x <= max.x && min.y <= max.y && min.z <= max.z); }
  void extend(const glm::dvec3& point);
  void extend(const Aabb& other);
  glm::dvec3 size() const { return empty() ? glm::dvec3(0.0) : max - min; }
};

// The exact world bounding box of the scan's valid extent: the pixel areas (not only the
// centres) of a Cartesian image, the annular sector of a fan including its arcs' extremes.
Aabb world_bounds(const Scan& scan);

}  // namespace echoslice::io
