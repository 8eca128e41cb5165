#pragma once
// Each video picture's metadata record (docs/protocol.md, "Video"), the JSON an SEI message
// carries: {"frame", "repeat", "scan_time_range", "camera": {"eye", "target", "up",
// "fov_deg" | "ortho_height_m"}, "settings_version", "quality"}.

#include <string>

#include "echoslice/daemon/pipeline/latest_frame.hpp"

namespace echoslice::daemon {

// `repeat`: the picture shows a frame an earlier picture showed (the renderer was slower than
// the video's rate).
std::string video_metadata_json(const Frame& frame, bool repeat);

}  // namespace echoslice::daemon
