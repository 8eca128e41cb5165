#include "echoslice/render/core/camera.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <glm/geometric.hpp>
#include <glm/gtc/matrix_transform.hpp>

#include "echoslice/io/core/assert.hpp"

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

namespace {

constexpr double kDegree = std::numbers::pi / 180.0;

// Rodrigues' rotation of v by `angle` radians about the unit axis.
glm::dvec3 rotated(const glm::dvec3& v, const glm::dvec3& axis, double angle) {
  return v * std::cos(angle) + glm::cross(axis, v) * std::sin(angle) +
         axis * glm::dot(axis, v) * (1.0 - std::cos(angle));
}

}  // namespace

Camera orbited(const Camera& camera, double azimuth_deg, double elevation_deg) {
  const glm::dvec3 up = glm::normalize(camera.up);
  glm::dvec3 offset = rotated(camera.eye - camera.target, up, azimuth_deg * kDegree);
  const double distance = glm::length(offset);
  const double elevation = std::asin(std::clamp(glm::dot(offset, up) / distance, -1.0, 1.0));
  const double limit = 89.0 * kDegree;
  const double turned = std::clamp(elevation + elevation_deg * kDegree, -limit, limit);
  // Towards the up axis is about forward × up (the view's right), negated.
  const glm::dvec3 right = glm::normalize(glm::cross(-offset, up));
  offset = rotated(offset, right, -(turned - elevation));
  Camera result = camera;
  result.eye = camera.target + offset;
  return result;
}

Camera zoomed(const Camera& camera, double factor) {
  ECHOSLICE_ASSERT(factor > 0.0 && std::isfinite(factor), "a zoom factor is positive");
  Camera result = camera;
  if (camera.ortho_height_m) {
    result.ortho_height_m = *camera.ortho_height_m / factor;
  } else {
    result.eye = camera.target + (camera.eye - camera.target) / factor;
  }
  return result;
}

Camera panned(const Camera& camera, double right, double up) {
  const glm::dvec3 forward = glm::normalize(camera.target - camera.eye);
  const glm::dvec3 right_axis = glm::normalize(glm::cross(forward, camera.up));
  const glm::dvec3 up_axis = glm::cross(right_axis, forward);
  const double view_height = camera.ortho_height_m
                                 ? *camera.ortho_height_m
                                 : 2.0 * glm::length(camera.target - camera.eye) *
                                       std::tan(camera.vertical_fov_deg * kDegree / 2.0);
  const glm::dvec3 shift = (right * right_axis + up * up_axis) * view_height;
  Camera result = camera;
  result.eye += shift;
  result.target += shift;
  return result;
}

}  // namespace echoslice::render
