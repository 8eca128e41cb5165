#pragma once
// A frame's quality record (render/core/frame_quality.hpp) as JSON, one form for /status and
// the WebSocket's frame header (docs/protocol.md, "Frame quality").

#include <nlohmann/json.hpp>

#include "echoslice/render/core/frame_quality.hpp"

namespace echoslice::daemon {

// {"level", "exact", "planes", "render_scale", "shadow_divisor", "planes_per_step",
//  "refining", "budget_ms"}.
nlohmann::json quality_json(const render::FrameQuality& quality);

}  // namespace echoslice::daemon
