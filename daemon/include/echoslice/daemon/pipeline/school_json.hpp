#pragma once
// Fish schools (reconstruction/school_detection.hpp) as JSON, one form for `echoslice schools`,
// /status and the WebSocket's school events (docs/protocol.md, "Schools").

#include <optional>
#include <vector>

#include <nlohmann/json.hpp>

#include "echoslice/io/core/scan_metadata.hpp"
#include "echoslice/reconstruction/school_detection.hpp"

namespace echoslice::daemon {

// {"id", "open", "centroid_m", "depth_m", "bounds_m", "volume_m3", "mean_intensity",
//  "mean_sv_db" (Sv data) or "mean_db" (other dB data), "biomass_index" (Σ sv·V, Sv data),
//  "first_ping", "last_ping", "first_time_s", "last_time_s", "samples"}.
nlohmann::json school_json(const reconstruction::School& school,
                           const std::optional<io::DbScale>& db);

// The detection's rule: threshold, minimum samples, linking distance, … as given.
nlohmann::json school_rule_json(const reconstruction::SchoolDetection& rule);

}  // namespace echoslice::daemon
