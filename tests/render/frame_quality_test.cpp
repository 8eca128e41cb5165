// The frame-time budget's ladder and controller (render/core/frame_quality.hpp), without GL:
// the controller against a model of the renderer's frame time.

#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "echoslice/render/core/frame_quality.hpp"

namespace echoslice::render {
namespace {

// A renderer's frame time: a fixed part, and per plane a part for its polygons and one for
// its fragments (the measured shape, docs/performance.md), with another per-plane overhead
// than the controller's model assumes.
struct ModelRenderer {
  double fixed_ms = 6.0;
  double polygon_ms = 0.25;  // per plane
  double fragment_ms = 1.9;  // per plane at the full size
  std::uint32_t configured_planes = 1550;
  double ms(std::uint32_t level) const {
    const QualityLevel& q = quality_ladder()[level];
    const double planes =
        q.max_planes == 0 ? configured_planes : std::min(configured_planes, q.max_planes);
    return fixed_ms + planes * (polygon_ms + fragment_ms * q.render_scale * q.render_scale);
  }
};

TEST(QualityLadder, LevelZeroIsTheConfiguredImageAndNoLevelCostsMoreThanTheOneAbove) {
  RenderSettings configured;
  configured.shadows.buffer_divisor = 4;
  const RenderSettings zero = at_quality_level(configured, 0);
  EXPECT_FALSE(zero.max_planes);
  EXPECT_EQ(zero.render_scale, 1.0);
  EXPECT_EQ(zero.shadows.buffer_divisor, 4u);
  EXPECT_TRUE(frame_quality(zero, 0).exact());
  for (const std::uint32_t planes : {20u, 100u, 300u, 1550u, 8000u}) {
    for (std::uint32_t l = 1; l <= coarsest_quality_level(); ++l) {
      EXPECT_LE(quality_cost(l, planes), quality_cost(l - 1, planes)) << l << ", " << planes;
    }
    // Even a survey of few planes gets a frame of a quarter of the cost or less (pixels).
    EXPECT_LE(quality_cost(coarsest_quality_level(), planes), quality_cost(0, planes) / 4);
  }
  const RenderSettings coarsest = at_quality_level(configured, coarsest_quality_level());
  EXPECT_EQ(coarsest.shadows.buffer_divisor, 8u);
  EXPECT_EQ(coarsest.max_planes, 32u);
  EXPECT_EQ(coarsest.shadows.planes_per_step, 4u);
  configured.shadows.planes_per_step = 2;  // a configured count is kept
  EXPECT_EQ(at_quality_level(configured, coarsest_quality_level()).shadows.planes_per_step, 2u);
  configured.shadows.buffer_divisor = 12;  // × 2 would pass the shader's 16
  EXPECT_EQ(at_quality_level(configured, coarsest_quality_level()).shadows.buffer_divisor, 16u);
}

TEST(QualityLadder, RenderedSizeIsTheScaledSizeRoundedAndNeverNothing) {
  RenderSettings s;
  s.width = 768;
  s.height = 407;
  s.render_scale = 0.5;
  EXPECT_EQ(render_width(s), 384u);
  EXPECT_EQ(render_height(s), 204u);  // 203.5 rounds up
  s.width = 1;
  s.height = 1;
  s.render_scale = 0.25;
  EXPECT_EQ(render_width(s), 1u);
  EXPECT_EQ(render_height(s), 1u);
}

TEST(QualityController, WithoutABudgetEveryFrameIsExact) {
  QualityController controller(0.0);
  controller.observe(0, 1000, 5000.0);
  EXPECT_EQ(controller.next_level(false, 1000), 0u);
  EXPECT_EQ(controller.next_level(true, 1000), 0u);
}

// The default survey's shape: a full frame of 3.3 s, a budget of 100 ms. The controller
// settles within a few frames on a level the renderer renders within the budget, within one
// level of the best that fits, and stays there.
TEST(QualityController, SettlesOnTheBestLevelThatFitsTheBudgetAndStaysThere) {
  const ModelRenderer renderer;
  const double budget = 100.0;
  std::uint32_t best_fitting = coarsest_quality_level();
  for (std::uint32_t l = 0; l <= coarsest_quality_level(); ++l) {
    if (renderer.ms(l) <= budget * QualityController::kHeadroom) {
      best_fitting = l;
      break;
    }
  }
  ASSERT_GT(best_fitting, 0u);
  QualityController controller(budget);
  std::vector<std::uint32_t> levels;
  for (int frame = 0; frame < 30; ++frame) {
    const std::uint32_t level = controller.next_level(false, renderer.configured_planes);
    levels.push_back(level);
    controller.observe(level, renderer.configured_planes, renderer.ms(level));
  }
  for (std::size_t i = 10; i < levels.size(); ++i) {
    EXPECT_LE(renderer.ms(levels[i]), budget) << "frame " << i;
    EXPECT_LE(levels[i], best_fitting + 1) << "frame " << i;
    EXPECT_EQ(levels[i], levels[10]) << "frame " << i;
  }
}

TEST(QualityController, ASlowFrameDropsAtOnceAndRecoveryIsOneStepAFrame) {
  ModelRenderer renderer;
  renderer.configured_planes = 30;  // a small survey: full quality fits
  QualityController controller(100.0);
  for (int i = 0; i < 6; ++i) controller.observe(0, 30, renderer.ms(0));
  EXPECT_EQ(controller.next_level(false, 30), 0u);
  renderer.configured_planes = 1550;  // the store filled, the view widened
  controller.observe(0, 1550, renderer.ms(0));
  const std::uint32_t dropped = controller.next_level(false, 1550);
  EXPECT_GE(dropped, 5u) << "a 3.3 s frame: at most 256 planes";
  std::uint32_t level = dropped;
  for (int i = 0; i < 40; ++i) {
    controller.observe(level, 1550, renderer.ms(level));
    const std::uint32_t next = controller.next_level(false, 1550);
    if (next < level) {
      EXPECT_EQ(quality_cost(next, 1550), quality_cost(level - 1, 1550))
          << "at most one step of cost up a frame: " << level << " → " << next;
    }
    level = next;
  }
  EXPECT_LE(renderer.ms(level), 100.0);
  EXPECT_GT(renderer.ms(level - 1), 100.0 * QualityController::kHeadroom * 0.9)
      << "and as good as the budget allows";
}

TEST(QualityController, AStillSceneIsRenderedExactly) {
  QualityController controller(100.0);
  controller.observe(coarsest_quality_level(), 1550, 50.0);
  EXPECT_GT(controller.next_level(false, 1550), 0u);
  EXPECT_EQ(controller.next_level(true, 1550), 0u);
}

TEST(QualityController, TheRecordSaysWhatTheFrameWasRenderedAt) {
  RenderSettings configured;
  FrameQuality q = frame_quality(at_quality_level(configured, 9), 9);
  q.planes = 128;
  q.planes_per_step = 2;
  q.budget_ms = 100.0;
  EXPECT_FALSE(q.exact());
  EXPECT_EQ(quality_header(q),
            "level=9 exact=0 planes=128 scale=0.5 shadow_divisor=4 planes_per_step=2 refining=0 "
            "budget_ms=100");
  configured.light.enabled = false;
  EXPECT_EQ(frame_quality(at_quality_level(configured, 0), 0).shadow_divisor, 0u);
}

}  // namespace
}  // namespace echoslice::render
