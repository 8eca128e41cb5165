#pragma once
// `echoslice render`: a recording (survey, PLUS sequence, KMALL) as it looks after its last scan,
// or one frame per arriving scan as the stream grows.

#include <cstdint>
#include <filesystem>
#include <optional>

#include "echoslice/daemon/config/render_options.hpp"
#include "echoslice/io/recordings/recording.hpp"

namespace echoslice::cli {

struct RenderCommandOptions {
  std::filesystem::path input;
  std::filesystem::path output;               // an image file; a directory with `frames_every`
  std::optional<std::uint32_t> frames_every;  // write a frame after every N-th scan
  io::RecordingOptions recording;             // calibration, dB range (its limits: render's)
  daemon::RenderOptions render;               // what the configuration also sets
};

// Exit status: 0 written; 1 failed (message on stderr); 2 input unusable.
int run_render_command(const RenderCommandOptions& options);

}  // namespace echoslice::cli
