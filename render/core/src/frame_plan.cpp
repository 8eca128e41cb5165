#include "echoslice/render/core/frame_plan.hpp"

#include <algorithm>
#include <cmath>

#include <glm/gtc/matrix_transform.hpp>

#include "echoslice/io/core/assert.hpp"

namespace echoslice::render {

namespace {

glm::dvec3 box_corner(const io::Aabb& box, int corner) {
  return {(corner & 1) ? box.max.x : box.min.x, (corner & 2) ? box.max.y : box.min.y,
          (corner & 4) ? box.max.z : box.min.z};
}

// The planes span the bounds' depth range in front of the eye, `spacing` apart: the
// configured spacing, the configured count across the range, or the newest scan's resolution.
void plan_planes(const RenderSettings& settings, const FrameScene& scene, FramePlan& plan) {
  double near_depth = 1e300, far_depth = -1e300;
  if (!scene.bounds.empty()) {
    for (int corner = 0; corner < 8; ++corner) {
      const glm::dvec3 p = box_corner(scene.bounds, corner);
      const double depth = -(plan.view * glm::dvec4(p - scene.origin, 1.0)).z;
      near_depth = std::min(near_depth, depth);
      far_depth = std::max(far_depth, depth);
    }
  }
  plan.near_clip =
      plan.perspective ? std::max(1e-3 * std::max(far_depth, 1e-3), near_depth) : near_depth;
  plan.far_depth = far_depth;
  plan.span = far_depth - plan.near_clip;
  plan.spacing = 0.0;
  plan.planes = 0;
  plan.configured_planes = 0;
  if (!scene.bounds.empty() && scene.drawn > 0 && plan.span > 0.0) {
    double spacing = 0.0;
    if (settings.sample_spacing_m) {
      spacing = *settings.sample_spacing_m;
    } else if (settings.planes) {
      spacing = plan.span / *settings.planes;
    } else {
      spacing = scene.newest_resolution_m;
    }
    plan.configured_planes =
        static_cast<std::uint32_t>(std::min<double>(std::ceil(plan.span / spacing), kMaxPlanes));
    if (settings.max_planes && plan.configured_planes > *settings.max_planes) {
      // A budgeted frame; just under the cap's count, so that rounding up gives the cap.
      spacing = plan.span / (*settings.max_planes - 1e-6);
    }
    plan.planes =
        static_cast<std::uint32_t>(std::min<double>(std::ceil(plan.span / spacing), kMaxPlanes));
    plan.spacing = std::max(spacing, plan.span / kMaxPlanes);
  }
}

// The work list: each visible hexahedron meets the planes within its depth range; the
// geometry shader then runs only where a polygon may come out (llvmpipe runs it on one
// thread). Counted per drawing step first, then filled in order.
void plan_work(const RenderSettings& settings, const FrameScene& scene, FramePlan& plan) {
  const std::uint32_t planes = plan.planes;
  plan.work.clear();
  plan.step_starts.assign(planes + 1, 0);
  if (planes == 0) return;
  const bool back_to_front = plan.back_to_front;
  const double first = plan.first_depth();
  const double spacing = plan.spacing;
  auto step_of = [&](std::uint32_t plane) { return back_to_front ? planes - 1 - plane : plane; };
  const std::size_t count = scene.visible_corners.size();
  std::vector<std::uint32_t> begin(count), end(count);
  std::vector<std::uint32_t>& starts = plan.step_starts;
  for (std::size_t k = 0; k < count; ++k) {
    double lo = 1e300, hi = -1e300;
    for (const glm::dvec3& p : scene.visible_corners[k]) {
      const double depth = -(plan.view * glm::dvec4(p, 1.0)).z;
      lo = std::min(lo, depth);
      hi = std::max(hi, depth);
    }
    const double i0 = std::ceil((lo - first) / spacing - 1e-6);
    const double i1 = std::floor((hi - first) / spacing + 1e-6);
    begin[k] = static_cast<std::uint32_t>(std::clamp(i0, 0.0, static_cast<double>(planes)));
    end[k] = static_cast<std::uint32_t>(std::clamp(i1 + 1.0, 0.0, static_cast<double>(planes)));
    for (std::uint32_t i = begin[k]; i < end[k]; ++i) ++starts[step_of(i) + 1];
  }
  for (std::uint32_t i = 0; i < planes; ++i) starts[i + 1] += starts[i];
  plan.work.resize(starts[planes]);
  std::vector<std::uint32_t> fill(starts.begin(), starts.end() - 1);
  const bool oldest_first = back_to_front && settings.compositing == Compositing::AlphaBlend;
  for (std::size_t n = 0; n < count; ++n) {  // visible_corners is newest first
    const std::size_t k = oldest_first ? count - 1 - n : n;
    for (std::uint32_t i = begin[k]; i < end[k]; ++i) {
      plan.work[fill[step_of(i)]++] = {static_cast<std::uint32_t>(k), i};
    }
  }
}

// Where the bounds project (GL window coordinates, a pixel of margin): the passes after the
// slices need not look elsewhere.
void plan_frame_rect(const RenderSettings& settings, const FrameScene& scene, FramePlan& plan) {
  auto& r = plan.frame_rect;
  r = {0, 0, static_cast<int>(settings.width), static_cast<int>(settings.height)};
  double lo_x = 1e300, lo_y = 1e300, hi_x = -1e300, hi_y = -1e300;
  bool in_front = true;
  for (int corner = 0; corner < 8; ++corner) {
    const glm::dvec3 p = box_corner(scene.bounds, corner);
    const glm::dvec4 clip = plan.projection * plan.view * glm::dvec4(p - scene.origin, 1.0);
    if (!(clip.w > 1e-9)) in_front = false;
    const double px = (clip.x / clip.w + 1.0) * 0.5 * settings.width;
    const double py = (clip.y / clip.w + 1.0) * 0.5 * settings.height;
    lo_x = std::min(lo_x, px);
    hi_x = std::max(hi_x, px);
    lo_y = std::min(lo_y, py);
    hi_y = std::max(hi_y, py);
  }
  if (in_front) {
    r[0] = std::clamp(static_cast<int>(std::floor(lo_x)) - 1, 0, r[2]);
    r[1] = std::clamp(static_cast<int>(std::floor(lo_y)) - 1, 0, r[3]);
    r[2] = std::clamp(static_cast<int>(std::ceil(hi_x)) + 1, r[0], r[2]);
    r[3] = std::clamp(static_cast<int>(std::ceil(hi_y)) + 1, r[1], r[3]);
  }
}

// Multidirectional occlusion shading (docs/rendering.md, "Shading"): the occlusion lives on a
// grid that drifts with the light, steps of `planes_per_step` planes blurred by the steps'
// G_ε in between.
ShadingPlan plan_shading(const RenderSettings& settings, const FrameScene& scene,
                         const PlaneKernel& plane_kernel, const FramePlan& plan) {
  ShadingPlan s;
  const Light& light = settings.light;
  const std::uint32_t divisor = settings.shadows.buffer_divisor;
  s.focal_px = plan.perspective ? settings.height / (2.0 * plan.tan_half_fov)
                                : settings.height / *plan.camera.ortho_height_m;
  s.sign = plan.back_to_front ? -1.0 : 1.0;
  s.reference_s = s.sign * plan.plane_depth(0);
  // G_ε for one plane spacing, as its moments: the mean drifts the grid, the covariance is
  // each step's blur (m planes: m times the covariance).
  const KernelMoments moments = kernel_moments(plane_kernel(light, plan.spacing));
  s.drift = moments.mean / plan.spacing;
  // Grid texels of `divisor` frame pixels at the middle depth.
  double texel = divisor / s.pixels_per_metre(plan.perspective, plan.near_clip + 0.5 * plan.span);
  // The grid covers every light ray through the bounds (an affine map of their corners).
  glm::dvec2 lo(1e300), hi(-1e300);
  for (int corner = 0; corner < 8; ++corner) {
    const glm::dvec3 p = box_corner(scene.bounds, corner);
    const glm::dvec4 eye = plan.view * glm::dvec4(p - scene.origin, 1.0);
    const double z = std::max(-eye.z, plan.near_clip);
    // Perspective: the lateral position where the corner's view ray crosses depth z.
    const glm::dvec2 lateral = glm::dvec2(eye.x, eye.y) * (plan.perspective ? z / -eye.z : 1.0);
    const glm::dvec2 ray = lateral + (s.sign * z - s.reference_s) * s.drift;
    lo = glm::min(lo, ray);
    hi = glm::max(hi, ray);
  }
  texel = std::max({texel, (hi.x - lo.x) / (kMaxOcclusionGrid - 4.0),
                    (hi.y - lo.y) / (kMaxOcclusionGrid - 4.0)});
  s.texel = texel;
  s.grid_origin = lo - 2.0 * texel;
  s.grid_width = static_cast<int>(std::ceil((hi.x - lo.x) / texel) + 4.0);
  s.grid_height = static_cast<int>(std::ceil((hi.y - lo.y) / texel) + 4.0);
  const glm::dmat2 plane_covariance = moments.covariance / (texel * texel);  // texels²
  std::uint32_t per_step = settings.shadows.planes_per_step.value_or(0);
  if (per_step == 0) {
    // Steps no deeper than kStepTexels grid texels are wide (the occlusion is resolved about
    // alike across and along the view), and no more planes than the 9-point stencil blurs
    // exactly (docs/performance.md measures the choice).
    const double trace = plane_covariance[0][0] + plane_covariance[1][1];
    per_step = static_cast<std::uint32_t>(std::clamp(
        std::floor(std::min(0.9 / std::max(trace, 1e-12), kStepTexels * texel / plan.spacing)), 1.0,
        static_cast<double>(kMaxPlanesPerStep)));
  }
  s.planes_per_step = per_step;
  s.steps = (plan.planes + per_step - 1) / per_step;
  // The blur of a step of per_step planes: the stencil of per_step × the plane's covariance,
  // or, where that is wider than the stencil reaches, the kernel of a distance as much
  // wider (√per_step spacings: the same covariance) without its mean.
  s.stencil = covariance_stencil(plane_covariance * static_cast<double>(per_step));
  if (!s.stencil) {
    const OcclusionKernel wide = build_occlusion_kernel(
        light, plan.spacing * std::sqrt(static_cast<double>(per_step)), kSpreadTapsPerAxis);
    const glm::dvec2 mean = kernel_moments(wide).mean;
    ECHOSLICE_ASSERT(wide.taps.size() <= static_cast<std::size_t>(kMaxKernelTaps),
                     "the spread kernel fits the blur shader's taps");
    for (const KernelTap& tap : wide.taps) {
      const glm::dvec2 offset = (tap.offset - mean) / texel;
      s.taps.push_back({offset.x, offset.y, tap.weight});
    }
  }
  return s;
}

}  // namespace

void plan_frame(const RenderSettings& settings, const FrameScene& scene,
                const PlaneKernel& plane_kernel, FramePlan& plan) {
  plan.aspect =
      scene.aspect > 0.0 ? scene.aspect : static_cast<double>(settings.width) / settings.height;
  plan.camera = settings.camera        ? *settings.camera
                : scene.default_camera ? *scene.default_camera
                                       : default_camera(scene.bounds, plan.aspect);
  plan.perspective = !plan.camera.ortho_height_m.has_value();
  plan.tan_half_fov = std::tan(plan.camera.vertical_fov_deg * 3.14159265358979323846 / 360.0);
  // Everything GL sees is relative to the frame origin.
  plan.view = view_matrix(plan.camera) * glm::translate(glm::dmat4(1.0), scene.origin);
  plan_planes(settings, scene, plan);
  plan.shaded = settings.light.enabled && plan.planes > 0;
  if (plan.shaded) {
    ECHOSLICE_ASSERT(validate_light(settings.light).ok(),
                     "the light is validated with the configuration");
    ECHOSLICE_ASSERT(settings.shadows.buffer_divisor >= 1 && settings.shadows.buffer_divisor <= 16,
                     "the occlusion buffer divisor lies in [1, 16]");
  }
  plan.back_to_front = plan.shaded && light_behind(settings.light);
  plan_work(settings, scene, plan);
  plan.projection =
      projection_matrix(plan.camera, plan.aspect, std::max(plan.near_clip * 0.5, 1e-6),
                        std::max(plan.far_depth * 1.5, plan.near_clip + 1e-3));
  plan.shading.reset();
  if (plan.planes == 0 || plan.work.empty()) return;
  plan_frame_rect(settings, scene, plan);
  if (plan.shaded) plan.shading = plan_shading(settings, scene, plane_kernel, plan);
}

}  // namespace echoslice::render
