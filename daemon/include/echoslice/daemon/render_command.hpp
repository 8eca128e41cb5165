#pragma once
// `echoslice render`: a recording (survey, PLUS sequence, KMALL) as it looks after its last scan,
// or one frame per arriving scan as the stream grows.

#include <cstdint>
#include <filesystem>
#include <optional>

#include "echoslice/io/recording.hpp"
#include "echoslice/io/scan_validator.hpp"
#include "echoslice/render/render_settings.hpp"

namespace echoslice::daemon {

struct RenderCommandOptions {
  std::filesystem::path input;
  std::filesystem::path output;               // an image file; a directory with `frames_every`
  std::optional<std::uint32_t> frames_every;  // write a frame after every N-th scan
  std::optional<std::uint32_t> capacity;      // store size; none: every scan of the survey
  std::optional<double> time_to_live_s;
  std::uint32_t tile_grid = 1;
  render::RenderSettings settings;
  bool camera_from_config = false;  // the camera was set key by key, not by --eye/--target
  io::ValidationLimits limits;
  io::RecordingOptions recording;  // calibration, dB range (its limits: `limits`)
};

// Exit status: 0 written; 1 failed (message on stderr); 2 input unusable.
int run_render_command(const RenderCommandOptions& options);

}  // namespace echoslice::daemon
