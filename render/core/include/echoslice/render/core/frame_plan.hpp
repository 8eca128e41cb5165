#pragma once
// What a frame will draw, worked out before any GL call (Paper D, D.4; docs/rendering.md,
// "Shading"): the camera's matrices, the planes across the live bounds' depth, the work list
// of (hexahedron, plane) pairs bucketed by drawing step, where the bounds project, and for a
// shaded frame the occlusion grid that drifts with the light and each step's blur. GL-free,
// so each piece is tested without a context (tests/render/frame_plan_test.cpp); the
// renderer's passes only carry it out.

#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <vector>

#include <glm/mat4x4.hpp>
#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include "echoslice/io/core/scan_bounds.hpp"
#include "echoslice/render/core/camera.hpp"
#include "echoslice/render/core/occlusion_kernel.hpp"
#include "echoslice/render/core/render_settings.hpp"

namespace echoslice::render {

inline constexpr std::uint32_t kMaxPlanes = 8192;
inline constexpr std::uint32_t kMaxPlanesPerStep = 16;
inline constexpr int kMaxKernelTaps = 32;  // occlusion_blur.frag's u_taps
inline constexpr int kSpreadTapsPerAxis = 5;
// Steps no deeper than this many occlusion-grid texels are wide (docs/performance.md).
inline constexpr double kStepTexels = 2.0;
// The occlusion grid's largest side, texels.
inline constexpr double kMaxOcclusionGrid = 2048.0;

// What a plan is made from: the live set as the renderer holds it.
struct FrameScene {
  io::Aabb bounds;                   // world; empty: nothing stored
  glm::dvec3 origin{0.0};            // the frame origin, which positions are relative to
  std::uint32_t drawn = 0;           // hexahedra drawn (after transfer-function culling)
  double newest_resolution_m = 0.0;  // the newest scan's finest sample spacing
  // The drawn hexahedra's corners, relative to the origin, newest first.
  std::span<const std::array<glm::dvec3, 8>> visible_corners;
  // The camera when the settings have none (framing.hpp); none: default_camera(bounds).
  std::optional<Camera> default_camera = {};
  // The output's width / height when the settings' size is a scaled rendering of it
  // (RenderSettings::render_scale); 0: the settings' own.
  double aspect = 0.0;
};

// A shaded frame's occlusion grid (lateral metres in eye space at the reference depth, drifting
// with the light) and its steps.
struct ShadingPlan {
  double focal_px = 0.0;     // pixels per metre at 1 m (perspective), or per metre (ortho)
  double sign = 1.0;         // +1 near to far, −1 far to near
  double reference_s = 0.0;  // the signed depth where the grid does not drift
  glm::dvec2 drift{0.0};     // metres sideways per metre of traversal
  double texel = 0.0;        // metres
  glm::dvec2 grid_origin{0.0};
  int grid_width = 0;
  int grid_height = 0;
  std::uint32_t planes_per_step = 1;
  std::uint32_t steps = 0;
  // Each step's blur: the 9-point covariance stencil, or where that does not reach, taps of a
  // wider kernel without its mean (x, y offset in texels, weight).
  std::optional<std::array<double, 9>> stencil;
  std::vector<std::array<double, 3>> taps;

  double pixels_per_metre(bool perspective, double depth) const {
    return perspective ? focal_px / depth : focal_px;
  }
};

struct FramePlan {
  Camera camera;
  double aspect = 1.0;
  bool perspective = true;
  double tan_half_fov = 0.0;
  glm::dmat4 view{1.0};  // origin-relative world → eye
  glm::dmat4 projection{1.0};
  double near_clip = 0.0;
  double far_depth = 0.0;
  double span = 0.0;  // the planes' depth range
  double spacing = 0.0;
  std::uint32_t planes = 0;
  std::uint32_t configured_planes = 0;  // without RenderSettings::max_planes
  bool shaded = false;
  bool back_to_front = false;  // a light behind the volume: far to near, `over`
  // (hexahedron, plane) pairs whose depth ranges overlap, in drawing order: plane by plane,
  // within a plane newest first (under) or, drawing far to near with blending, oldest first.
  std::vector<std::array<std::uint32_t, 2>> work;
  std::vector<std::uint32_t> step_starts;  // work offset of each drawing step; planes + 1
  // Where the bounds project, a pixel of margin (GL window coordinates x0, y0, x1, y1); the
  // whole frame where a corner lies behind the eye.
  std::array<int, 4> frame_rect{0, 0, 0, 0};
  std::optional<ShadingPlan> shading;  // a shaded frame with work

  double first_depth() const { return near_clip + 0.5 * spacing; }
  // The depth of the plane drawn `drawn`-th (fractional: between planes).
  double plane_depth(double drawn) const {
    return first_depth() + (back_to_front ? planes - 1 - drawn : drawn) * spacing;
  }
};

// G_ε for the light at one plane spacing (the renderer keeps the last one).
using PlaneKernel = std::function<const OcclusionKernel&(const Light& light, double spacing)>;

// Plans the frame into `plan`, whose vectors keep their storage from frame to frame.
// `settings` are validated (configuration, controls).
void plan_frame(const RenderSettings& settings, const FrameScene& scene,
                const PlaneKernel& plane_kernel, FramePlan& plan);

}  // namespace echoslice::render
