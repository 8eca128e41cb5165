#include "echoslice/render/camera.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <glm/geometric.hpp>
#include <glm/gtc/matrix_transform.hpp>

#include "echoslice/io/assert.hpp"

namespace echoslice::render {

glm::dmat4 view_matrix(const Camera& camera) {
  const glm::dvec3 forward = glm::normalize(camera.target - camera.eye);
  const glm::dvec3 right = glm::normalize(glm::cross(forward, camera.up));
  const glm::dvec3 up = glm::cross(right, forward);
  glm::dmat4 view(1.0);
  for (int c = 0; c < 3; ++c) {
    view[c][0] = right[c];
    view[c][1] = up[c];
    view[c][2] = -forward[c];
  }
  view[3][0] = -glm::dot(right, camera.eye);
  view[3][1] = -glm::dot(up, camera.eye);
  view[3][2] = glm::dot(forward, camera.eye);
  return view;
}

glm::dmat4 projection_matrix(const Camera& camera, double aspect, double near_m, double far_m) {
  ECHOSLICE_ASSERT(far_m > near_m && near_m > 0.0, "0 < near < far");
  if (camera.ortho_height_m) {
    const double h = *camera.ortho_height_m / 2.0;
    return glm::ortho(-h * aspect, h * aspect, -h, h, near_m, far_m);
  }
  return glm::perspective(camera.vertical_fov_deg * std::numbers::pi / 180.0, aspect, near_m,
                          far_m);
}

Camera default_camera(const io::Aabb& bounds, double aspect) {
  Camera camera;
  const glm::dvec3 centre = bounds.empty() ? glm::dvec3(0.0) : 0.5 * (bounds.min + bounds.max);
  const double radius = bounds.empty() ? 1.0 : std::max(0.5 * glm::length(bounds.size()), 1e-3);
  // Compass azimuth: from the south-west, 30° off the y axis; a sheet thin along x (a short
  // recording whose fans span y) is seen from 30° off the x axis instead, not edge-on.
  const glm::dvec3 size = bounds.empty() ? glm::dvec3(1.0) : bounds.size();
  const bool thin_along_x = size.x < 0.25 * size.y;
  const double azimuth = (thin_along_x ? 240.0 : 210.0) * std::numbers::pi / 180.0;
  const double elevation = 30.0 * std::numbers::pi / 180.0;
  const glm::dvec3 direction(std::sin(azimuth) * std::cos(elevation),
                             std::cos(azimuth) * std::cos(elevation), std::sin(elevation));
  const double half_fov = camera.vertical_fov_deg * std::numbers::pi / 360.0;
  const double fit = std::min(half_fov, std::atan(std::tan(half_fov) * aspect));
  camera.target = centre;
  camera.eye = centre + direction * (radius / std::sin(fit));
  camera.up = glm::dvec3(0.0, 0.0, 1.0);
  return camera;
}

}  // namespace echoslice::render
