#pragma once
// The frame-time budget (docs/rendering.md, "Frame budget"): a ladder of quality levels, each
// cheaper than the one above it, and a controller that picks every frame's level from the
// measured times of the frames before it, so that a live picture keeps its rate on a machine
// without a GPU, and refines to the configured image when the scene is still. GL-free.

#include <cstdint>
#include <optional>
#include <span>
#include <string>

#include "echoslice/render/core/render_settings.hpp"

namespace echoslice::render {

// One rung of the ladder: what it does to the configured settings.
struct QualityLevel {
  std::uint32_t max_planes = 0;  // 0: the configured planes
  double render_scale = 1.0;
  std::uint32_t shadow_divisor_factor = 1;  // the occlusion grid's divisor × this (at most 16)
  // Planes between occlusion updates where the configuration leaves it to the grid (0: so
  // left). Few, thick slabs would otherwise take a step each: ~0.2 ms a step on llvmpipe.
  std::uint32_t planes_per_step = 0;
};

// Level 0 is the configured image; each level below is cheaper or the same (a survey with
// fewer planes than a level's cap is unchanged by it): first fewer planes (down to 256),
// then fewer pixels and planes (128 planes at ¾ of a side, then at ½, ⅜, ¼ with four planes
// to an occlusion step), then fewer planes at ¼ and a coarser occlusion grid. On the default
// survey 128 planes at ¼ of a side beat 64 at ½ in both time and PSNR (docs/performance.md).
std::span<const QualityLevel> quality_ladder();
std::uint32_t coarsest_quality_level();

// A frame's cost in the controller's model: planes × (kPlaneOverhead + rendered pixels /
// output pixels). Per plane a frame pays for its polygons (the geometry shader, set-up,
// binning, its hexahedra's geometry-shader runs) whatever the size, and for its fragments in
// proportion to the pixels: on the default synthetic survey at 768 × 407 shaded with 256
// pings (docs/performance.md, "Frame budget"), about a quarter of a full-size plane's
// fragments.
inline constexpr double kPlaneOverhead = 0.25;
double quality_cost(std::uint32_t level, std::uint32_t configured_planes);

// What a frame was rendered at: one record for every output (/status, /metrics, the HTTP
// headers, the WebSocket header, the raw frame stream's header).
struct FrameQuality {
  std::uint32_t level = 0;  // 0: exactly the configured image
  double render_scale = 1.0;
  std::uint32_t shadow_divisor = 0;  // 0: unshaded
  std::uint32_t planes = 0;          // as rendered (FrameStats)
  std::uint32_t planes_per_step = 0;
  double budget_ms = 0.0;  // 0: no budget
  bool refining = false;   // a still scene's refinement frame, over the budget on purpose
  bool exact() const { return level == 0; }
};

// The configured settings at `level` of the ladder.
RenderSettings at_quality_level(const RenderSettings& configured, std::uint32_t level);
// The record of a frame rendered with `settings` = at_quality_level(configured, level).
FrameQuality frame_quality(const RenderSettings& settings, std::uint32_t level);
// The record as one header line: "level=9 exact=0 planes=128 scale=0.5 shadow_divisor=4
// planes_per_step=2 refining=0 budget_ms=100" (X-Frame-Quality).
std::string quality_header(const FrameQuality& quality);

// Picks each frame's level. The rule (docs/rendering.md, "Frame budget"):
// - each rendered frame's time t and cost c (quality_cost) give the time per unit of cost,
//   t / c, smoothed (a running mean of its logarithm, weight ½);
// - a live frame (something changed) takes the best level whose predicted time is within
//   budget × kHeadroom; it goes down as far as it must at once, but up only one step of cost
//   a frame, and only when that step's prediction is within kHysteresis of the target;
// - a still frame (nothing changed since the last) is level 0, the configured image, over
//   the budget on purpose; after it nothing is rendered until something changes.
// With no budget (0) every frame is level 0.
class QualityController {
 public:
  static constexpr double kHeadroom = 0.8;
  static constexpr double kHysteresis = 0.9;

  explicit QualityController(double budget_ms = 0.0) : budget_ms_(budget_ms) {}
  double budget_ms() const { return budget_ms_; }

  // The level of the next frame; `still`: nothing changed since the frame before;
  // `configured_planes`: the planes of the configured image (FrameStats, the last frame).
  std::uint32_t next_level(bool still, std::uint32_t configured_planes) const;
  // A frame rendered at `level` of a survey of `configured_planes` took `ms`.
  void observe(std::uint32_t level, std::uint32_t configured_planes, double ms);
  // The predicted time of a frame at `level`; none before the first frame.
  std::optional<double> predicted_ms(std::uint32_t level, std::uint32_t configured_planes) const;
  std::uint32_t last_level() const { return last_level_; }

 private:
  double budget_ms_;
  std::optional<double> ms_per_cost_;
  std::uint32_t last_level_ = 0;
};

}  // namespace echoslice::render
