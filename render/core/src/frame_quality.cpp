#include "echoslice/render/core/frame_quality.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include <fmt/format.h>

#include "echoslice/io/core/assert.hpp"

namespace echoslice::render {

namespace {

constexpr std::array<QualityLevel, 16> kLadder{{
    {0, 1.0, 1, 0},
    {1024, 1.0, 1, 0},
    {768, 1.0, 1, 0},
    {512, 1.0, 1, 0},
    {384, 1.0, 1, 0},
    {256, 1.0, 1, 0},
    {256, 0.75, 1, 0},
    {192, 0.75, 1, 0},
    {128, 0.75, 1, 0},
    {128, 0.5, 1, 4},
    {128, 0.375, 1, 4},
    {128, 0.25, 1, 4},
    {96, 0.25, 1, 4},
    {64, 0.25, 2, 4},
    {48, 0.25, 2, 4},
    {32, 0.25, 2, 4},
}};

}  // namespace

std::span<const QualityLevel> quality_ladder() { return kLadder; }
std::uint32_t coarsest_quality_level() { return static_cast<std::uint32_t>(kLadder.size() - 1); }

double quality_cost(std::uint32_t level, std::uint32_t configured_planes) {
  const QualityLevel& q = kLadder[level];
  const std::uint32_t planes =
      q.max_planes == 0 ? configured_planes : std::min(configured_planes, q.max_planes);
  return std::max(1u, planes) * (kPlaneOverhead + q.render_scale * q.render_scale);
}

std::uint32_t render_width(const RenderSettings& settings) {
  return std::max(1u,
                  static_cast<std::uint32_t>(std::lround(settings.width * settings.render_scale)));
}

std::uint32_t render_height(const RenderSettings& settings) {
  return std::max(1u,
                  static_cast<std::uint32_t>(std::lround(settings.height * settings.render_scale)));
}

RenderSettings at_quality_level(const RenderSettings& configured, std::uint32_t level) {
  ECHOSLICE_ASSERT(level < kLadder.size(), "a level of the ladder");
  RenderSettings settings = configured;
  const QualityLevel& q = kLadder[level];
  if (q.max_planes > 0) settings.max_planes = q.max_planes;
  settings.render_scale = q.render_scale;
  settings.shadows.buffer_divisor =
      std::min(16u, configured.shadows.buffer_divisor * q.shadow_divisor_factor);
  if (q.planes_per_step > 0 && !configured.shadows.planes_per_step) {
    settings.shadows.planes_per_step = q.planes_per_step;
  }
  return settings;
}

FrameQuality frame_quality(const RenderSettings& settings, std::uint32_t level) {
  FrameQuality quality;
  quality.level = level;
  quality.render_scale = settings.render_scale;
  quality.shadow_divisor = settings.light.enabled ? settings.shadows.buffer_divisor : 0;
  return quality;
}

std::string quality_header(const FrameQuality& q) {
  return fmt::format(
      "level={} exact={} planes={} scale={:g} shadow_divisor={} planes_per_step={} refining={} "
      "budget_ms={:g}",
      q.level, q.exact() ? 1 : 0, q.planes, q.render_scale, q.shadow_divisor, q.planes_per_step,
      q.refining ? 1 : 0, q.budget_ms);
}

std::optional<double> QualityController::predicted_ms(std::uint32_t level,
                                                      std::uint32_t configured_planes) const {
  if (!ms_per_cost_) return std::nullopt;
  return *ms_per_cost_ * quality_cost(level, configured_planes);
}

std::uint32_t QualityController::next_level(bool still, std::uint32_t configured_planes) const {
  if (budget_ms_ <= 0.0 || still) return 0;
  if (!ms_per_cost_) return coarsest_quality_level() / 2;  // nothing measured yet: middling
  const double target = budget_ms_ * kHeadroom;
  const auto cost = [&](std::uint32_t l) { return quality_cost(l, configured_planes); };
  std::uint32_t level = coarsest_quality_level();
  for (std::uint32_t l = 0; l <= coarsest_quality_level(); ++l) {
    if (*predicted_ms(l, configured_planes) <= target) {
      level = l;
      break;
    }
  }
  if (level >= last_level_ || last_level_ == 0) return level;
  // Up one step of cost: the best level that costs what the one above the last does.
  std::uint32_t up = last_level_ - 1;
  while (up > 0 && cost(up - 1) == cost(up)) --up;
  if (cost(up) == cost(last_level_)) return up;  // the same frame, a better name
  return *predicted_ms(up, configured_planes) <= target * kHysteresis ? up : last_level_;
}

void QualityController::observe(std::uint32_t level, std::uint32_t configured_planes, double ms) {
  ECHOSLICE_ASSERT(level <= coarsest_quality_level(), "a level of the ladder");
  last_level_ = level;
  if (!(ms > 0.0) || !std::isfinite(ms)) return;
  const double estimate = ms / quality_cost(level, configured_planes);
  ms_per_cost_ =
      ms_per_cost_ ? std::exp(0.5 * (std::log(*ms_per_cost_) + std::log(estimate))) : estimate;
}

}  // namespace echoslice::render
