#include "echoslice/io/core/scan_bounds.hpp"

#include <cmath>
#include <numbers>
#include <vector>

#include <glm/vec4.hpp>

namespace echoslice::io {

namespace {

constexpr double kDegToRad = std::numbers::pi / 180.0;

// Angle of the boundary between columns c − 1 and c (c in [0, width]).
double column_edge_angle_deg(const FanGeometry& fan, std::uint32_t width, std::uint32_t c) {
  if (fan.beam_angles_deg.empty()) {
    return fan.angle_start_deg +
           static_cast<double>(c) / width * (fan.angle_stop_deg - fan.angle_start_deg);
  }
  const auto edges = fan_edge_angles_deg(fan);
  if (c == 0) return edges[0];
  if (c >= fan.beam_angles_deg.size()) return edges[1];
  return 0.5 * (fan.beam_angles_deg[c - 1] + fan.beam_angles_deg[c]);
}

glm::dvec3 to_world(const glm::dmat4& pose, glm::dvec2 plane_point) {
  return glm::dvec3(pose * glm::dvec4(plane_point, 0.0, 1.0));
}

}  // namespace

void Aabb::extend(const glm::dvec3& point) {
  min = glm::min(min, point);
  max = glm::max(max, point);
}

void Aabb::extend(const Aabb& other) {
  if (other.empty()) return;
  extend(other.min);
  extend(other.max);
}

Aabb world_bounds(const Scan& scan) {
  return geometry_bounds(scan.geometry, scan.width, scan.height, scan.valid_rect(), scan.pose);
}

Aabb geometry_bounds(const ScanGeometry& geometry, std::uint32_t width, std::uint32_t height,
                     const PixelRect& r, const glm::dmat4& pose) {
  Aabb box;
  if (r.width == 0 || r.height == 0) return box;
  if (const auto* g = std::get_if<CartesianGeometry>(&geometry)) {
    for (std::uint32_t corner = 0; corner < 4; ++corner) {
      const double u = (corner & 1u) ? r.x + r.width : r.x;
      const double v = (corner & 2u) ? r.y + r.height : r.y;
      box.extend(to_world(
          pose, {g->origin_m[0] + u * g->spacing_m[0], g->origin_m[1] + v * g->spacing_m[1]}));
    }
    return box;
  }
  const auto& fan = std::get<FanGeometry>(geometry);
  const double phi0 = column_edge_angle_deg(fan, width, r.x) * kDegToRad;
  const double phi1 = column_edge_angle_deg(fan, width, r.x + r.width) * kDegToRad;
  const double span = fan.range_stop_m - fan.range_start_m;
  const double rho0 = fan.range_start_m + span * r.y / height;
  const double rho1 = fan.range_start_m + span * (r.y + r.height) / height;

  // A world coordinate along an arc is ρ·(X_k sin φ + Y_k cos φ) + t_k, with X, Y the
  // pose's plane axes: its extremes lie at the sector's corners or where tan φ = X_k / Y_k.
  std::vector<double> angles{phi0, phi1};
  for (int k = 0; k < 3; ++k) {
    const double stationary = std::atan2(pose[0][k], pose[1][k]);
    for (double candidate :
         {stationary, stationary - std::numbers::pi, stationary + std::numbers::pi}) {
      if (candidate > std::min(phi0, phi1) && candidate < std::max(phi0, phi1)) {
        angles.push_back(candidate);
      }
    }
  }
  for (double rho : {rho0, rho1}) {
    for (double phi : angles) {
      box.extend(to_world(pose, {rho * std::sin(phi), rho * std::cos(phi)}));
    }
  }
  return box;
}

}  // namespace echoslice::io
