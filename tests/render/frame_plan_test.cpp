// The frame plan (frame_plan.hpp) without GL: planes, the work list's buckets and order, the
// projected rectangle and the occlusion grid, against what the geometry of a unit box seen
// straight down by an orthographic camera gives by hand.

#include "echoslice/render/core/frame_plan.hpp"

#include <array>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace echoslice::render {
namespace {

using ::testing::ElementsAre;

// A box from z0 to z1 over the unit square, its corners relative to the origin (0, 0, 0).
std::array<glm::dvec3, 8> slab(double z0, double z1) {
  std::array<glm::dvec3, 8> corners;
  for (int c = 0; c < 8; ++c) {
    corners[c] = {(c & 1) ? 1.0 : 0.0, (c & 2) ? 1.0 : 0.0, (c & 4) ? z1 : z0};
  }
  return corners;
}

// 100 × 100 pixels looking down −z at the unit cube from z = 10: depths 9 (its top) to 10,
// 2 m of view across, so 50 pixels a metre.
RenderSettings looking_down() {
  RenderSettings settings;
  settings.width = 100;
  settings.height = 100;
  Camera camera;
  camera.eye = {0.5, 0.5, 10.0};
  camera.target = {0.5, 0.5, 0.5};
  camera.up = {0.0, 1.0, 0.0};
  camera.ortho_height_m = 2.0;
  settings.camera = camera;
  settings.light.enabled = false;
  settings.sample_spacing_m = 0.25;
  return settings;
}

struct Scene {
  std::vector<std::array<glm::dvec3, 8>> corners;
  FrameScene frame() const {
    return {io::Aabb{{0.0, 0.0, 0.0}, {1.0, 1.0, 1.0}}, glm::dvec3(0.0),
            static_cast<std::uint32_t>(corners.size()), 0.1, corners};
  }
};

const PlaneKernel kKernel = [](const Light& light, double spacing) -> const OcclusionKernel& {
  static OcclusionKernel kernel;
  kernel = build_occlusion_kernel(light, spacing, 21);
  return kernel;
};

TEST(FramePlan, PlanesSpanTheBoundsDepthAtTheConfiguredSpacingCountOrResolution) {
  const Scene scene{{slab(0.0, 1.0)}};
  RenderSettings settings = looking_down();
  FramePlan plan;
  plan_frame(settings, scene.frame(), kKernel, plan);
  EXPECT_DOUBLE_EQ(plan.near_clip, 9.0);  // orthographic: the nearest corner, not clipped
  EXPECT_DOUBLE_EQ(plan.far_depth, 10.0);
  EXPECT_EQ(plan.planes, 4u);  // 1 m at 0.25 m
  EXPECT_DOUBLE_EQ(plan.plane_depth(0), 9.125);
  EXPECT_DOUBLE_EQ(plan.plane_depth(3), 9.875);

  settings.sample_spacing_m.reset();
  settings.planes = 8;
  plan_frame(settings, scene.frame(), kKernel, plan);
  EXPECT_EQ(plan.planes, 8u);
  EXPECT_DOUBLE_EQ(plan.spacing, 0.125);

  settings.planes.reset();  // the newest scan's resolution, 0.1 m: ⌈1 / 0.1⌉
  plan_frame(settings, scene.frame(), kKernel, plan);
  EXPECT_EQ(plan.planes, 10u);

  settings.sample_spacing_m = 1e-6;  // more than the most planes: as many as that, wider
  plan_frame(settings, scene.frame(), kKernel, plan);
  EXPECT_EQ(plan.planes, kMaxPlanes);
  EXPECT_DOUBLE_EQ(plan.spacing, 1.0 / kMaxPlanes);

  const Scene nothing_drawn{{}};
  plan_frame(looking_down(), nothing_drawn.frame(), kKernel, plan);
  EXPECT_EQ(plan.planes, 0u);
  EXPECT_TRUE(plan.work.empty());
}

TEST(FramePlan, EachHexahedronMeetsThePlanesInItsDepthRangeNewestFirstWithinAPlane) {
  // Newest first: the top half (depths 9–9.5: planes 0, 1), the bottom half (2, 3), and a
  // box through both (every plane).
  const Scene scene{{slab(0.5, 1.0), slab(0.0, 0.5), slab(0.0, 1.0)}};
  FramePlan plan;
  plan_frame(looking_down(), scene.frame(), kKernel, plan);
  using Item = std::array<std::uint32_t, 2>;
  EXPECT_THAT(plan.work, ElementsAre(Item{0, 0}, Item{2, 0}, Item{0, 1}, Item{2, 1}, Item{1, 2},
                                     Item{2, 2}, Item{1, 3}, Item{2, 3}));
  EXPECT_THAT(plan.step_starts, ElementsAre(0, 2, 4, 6, 8));
  EXPECT_FALSE(plan.back_to_front);
  EXPECT_FALSE(plan.shading.has_value());  // unlit
}

TEST(FramePlan, ALightBehindDrawsFarToNearAndOldestFirstWithinAPlane) {
  const Scene scene{{slab(0.5, 1.0), slab(0.0, 0.5), slab(0.0, 1.0)}};
  RenderSettings settings = looking_down();
  settings.light.enabled = true;
  settings.light.tilt_deg = 150.0;  // behind the volume (beyond 90° + the aperture)
  FramePlan plan;
  plan_frame(settings, scene.frame(), kKernel, plan);
  ASSERT_TRUE(plan.back_to_front);
  using Item = std::array<std::uint32_t, 2>;
  EXPECT_THAT(plan.work, ElementsAre(Item{2, 3}, Item{1, 3}, Item{2, 2}, Item{1, 2}, Item{2, 1},
                                     Item{0, 1}, Item{2, 0}, Item{0, 0}));
  EXPECT_DOUBLE_EQ(plan.plane_depth(0), 9.875);  // the farthest plane is drawn first
}

TEST(FramePlan, TheRectangleIsWhereTheBoundsProjectWithAPixelOfMargin) {
  const Scene scene{{slab(0.0, 1.0)}};
  FramePlan plan;
  plan_frame(looking_down(), scene.frame(), kKernel, plan);
  // The unit square in the middle of a 2 m view of 100 pixels: pixels 25 to 75, and one more
  // each side (±1 for rounding at the exact edges).
  EXPECT_NEAR(plan.frame_rect[0], 24, 1);
  EXPECT_NEAR(plan.frame_rect[1], 24, 1);
  EXPECT_NEAR(plan.frame_rect[2], 76, 1);
  EXPECT_NEAR(plan.frame_rect[3], 76, 1);
}

TEST(FramePlan, TheOcclusionGridHasTexelsOfTheDivisorAndCoversTheBoundsRays) {
  const Scene scene{{slab(0.0, 1.0)}};
  RenderSettings settings = looking_down();
  settings.light.enabled = true;
  settings.light.tilt_deg = 0.0;  // along the view: no drift
  settings.shadows.buffer_divisor = 4;
  settings.shadows.planes_per_step = 3;
  FramePlan plan;
  plan_frame(settings, scene.frame(), kKernel, plan);
  ASSERT_TRUE(plan.shading.has_value());
  const ShadingPlan& s = *plan.shading;
  EXPECT_DOUBLE_EQ(s.focal_px, 50.0);  // 100 pixels over 2 m
  EXPECT_NEAR(s.texel, 4.0 / 50.0, 1e-12);
  EXPECT_NEAR(s.drift.x, 0.0, 1e-9);
  EXPECT_NEAR(s.drift.y, 0.0, 1e-9);
  // 1 m of bounds across at 0.08 m a texel, two texels of border each side.
  EXPECT_EQ(s.grid_width, 13 + 4);
  EXPECT_EQ(s.grid_height, 13 + 4);
  EXPECT_NEAR(s.grid_origin.x, -0.5 - 2 * s.texel, 1e-9);  // eye space: the left edge, 2 texels out
  EXPECT_EQ(s.planes_per_step, 3u);
  EXPECT_EQ(s.steps, 2u);  // 4 planes in steps of 3

  settings.shadows.planes_per_step.reset();  // chosen: between 1 and the stencil's most
  plan_frame(settings, scene.frame(), kKernel, plan);
  EXPECT_GE(plan.shading->planes_per_step, 1u);
  EXPECT_LE(plan.shading->planes_per_step, kMaxPlanesPerStep);
  EXPECT_EQ(plan.shading->steps,
            (plan.planes + plan.shading->planes_per_step - 1) / plan.shading->planes_per_step);
}

}  // namespace
}  // namespace echoslice::render
