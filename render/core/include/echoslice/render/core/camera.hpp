#pragma once
// The camera of docs/rendering.md: eye, target, up, and a vertical field of view
// (perspective) or a view height (orthographic). Right = normalise(forward × up).

#include <optional>

#include <glm/mat4x4.hpp>
#include <glm/vec3.hpp>

#include "echoslice/io/core/scan_bounds.hpp"

namespace echoslice::render {

struct Camera {
  glm::dvec3 eye{0.0, -1.0, 0.0};
  glm::dvec3 target{0.0};
  glm::dvec3 up{0.0, 0.0, 1.0};
  double vertical_fov_deg = 35.0;        // perspective, unless:
  std::optional<double> ortho_height_m;  // orthographic: the view's height in metres
};

// World → eye: the eye at the origin looking down −z, +y up, +x right.
glm::dmat4 view_matrix(const Camera& camera);
// Eye → clip for an image of `aspect` = width / height between the near and far distances.
glm::dmat4 projection_matrix(const Camera& camera, double aspect, double near_m, double far_m);

// A viewpoint that shows the whole box obliquely: from the south-west-above of its centre
// (azimuth 210°, elevation 30°), far enough that the box fits the view.
Camera default_camera(const io::Aabb& bounds, double aspect);

// Relative moves for interactive viewers (the control API's "camera" command):
// Orbit about the target: the eye turns by `azimuth_deg` about the up axis (positive:
// counter-clockwise seen from above) and by `elevation_deg` towards the up axis (positive:
// higher), the elevation kept within ±89° so that the view never flips over the pole.
Camera orbited(const Camera& camera, double azimuth_deg, double elevation_deg);
// Closer by `factor` (> 1 closer, < 1 farther): the eye's distance to the target, or the
// orthographic view height, divided by it.
Camera zoomed(const Camera& camera, double factor);
// Eye and target move together along the view's right and up axes by `right` and `up`
// times the view's height at the target (a pan of 0.5 moves half a view).
Camera panned(const Camera& camera, double right, double up);

}  // namespace echoslice::render
