#pragma once
// What the configuration says about rendering, shared by `echoslice render`, echosliced's
// configuration and its controls: the renderer's settings, the store's size and time-to-live,
// tiling and the checks a scan passes. No command's paths: those are the command's own.

#include <cstdint>
#include <optional>

#include "echoslice/io/core/scan_validator.hpp"
#include "echoslice/reconstruction/near_field.hpp"
#include "echoslice/reconstruction/seabed.hpp"
#include "echoslice/render/core/render_settings.hpp"
#include "echoslice/render/core/view_defaults.hpp"

namespace echoslice::daemon {

struct RenderOptions {
  std::optional<std::uint32_t> capacity;  // store size; none: every scan of the survey
  std::optional<double> time_to_live_s;
  // 8 × 8 tiles: most of a sonar fan's water column and much of an ultrasound frame are
  // transparent and left out (docs/performance.md, "The frame-time budget").
  std::uint32_t tile_grid = 8;
  // Ultrasound's saturated near field is left out unless the configuration says otherwise.
  reconstruction::NearField near_field = {reconstruction::NearField::Mode::Saturated};
  // Sonar's sea bottom is found (or the sounder's taken) and the seabed marked unless it says
  // otherwise.
  reconstruction::Seabed seabed = {reconstruction::Seabed::Mode::Auto, 0.5, {}};
  render::RenderSettings settings;
  bool camera_from_config = false;  // the camera was set key by key, not by --eye/--target
  // What was given; the rest is decided from the data as frames are rendered
  // (render::apply_data_defaults).
  render::ViewChoices choices;
  io::ValidationLimits limits;
};

}  // namespace echoslice::daemon
