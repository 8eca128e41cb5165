#pragma once
// Frames for placing KMALL pings: vessel attitude to north-east-down, and north-east-down to the
// local east-north-up frame scans are posed in.

#include <glm/mat3x3.hpp>
#include <glm/vec3.hpp>

namespace echoslice::io::detail {

// Rotation vessel → north-east-down for roll, pitch, heading (Kongsberg: right-handed about
// x forward, y starboard, z down; applied heading · pitch · roll).
glm::dmat3 vessel_to_ned(double roll_deg, double pitch_deg, double heading_deg);

// north-east-down → east-north-up.
inline glm::dvec3 ned_to_enu(const glm::dvec3& ned) { return {ned.y, ned.x, -ned.z}; }

}  // namespace echoslice::io::detail
