#pragma once
// World-space extent of scans.

#include <limits>

#include <glm/vec3.hpp>

#include "echoslice/io/core/scan.hpp"

namespace echoslice::io {

struct Aabb {
  glm::dvec3 min{std::numeric_limits<double>::infinity()};
  glm::dvec3 max{-std::numeric_limits<double>::infinity()};

  bool empty() const { return !(min.x <= max.x && min.y <= max.y && min.z <= max.z); }
  void extend(const glm::dvec3& point);
  void extend(const Aabb& other);
  glm::dvec3 size() const { return empty() ? glm::dvec3(0.0) : max - min; }
};

// The exact bounding box, under `pose`, of the `valid` pixels of a width × height image of
// `geometry`: the pixel areas (not only the centres) of a Cartesian image, the annular
// sector of a fan including its arcs' extremes.
Aabb geometry_bounds(const ScanGeometry& geometry, std::uint32_t width, std::uint32_t height,
                     const PixelRect& valid, const glm::dmat4& pose);

// geometry_bounds of the scan's valid extent under its pose.
Aabb world_bounds(const Scan& scan);

}  // namespace echoslice::io
