#include "echoslice/daemon/serve/video/video_metadata.hpp"

#include <nlohmann/json.hpp>

#include "echoslice/daemon/pipeline/quality_json.hpp"

namespace echoslice::daemon {

namespace {

nlohmann::json vec(const glm::dvec3& v) { return {v.x, v.y, v.z}; }

}  // namespace

std::string video_metadata_json(const Frame& frame, bool repeat) {
  nlohmann::json camera = {{"eye", vec(frame.camera.eye)},
                           {"target", vec(frame.camera.target)},
                           {"up", vec(frame.camera.up)}};
  if (frame.camera.ortho_height_m) {
    camera["ortho_height_m"] = *frame.camera.ortho_height_m;
  } else {
    camera["fov_deg"] = frame.camera.vertical_fov_deg;
  }
  return nlohmann::json{{"frame", frame.number},
                        {"repeat", repeat},
                        {"scan_time_range", {frame.oldest_scan_time_s, frame.newest_scan_time_s}},
                        {"camera", camera},
                        {"settings_version", frame.settings_version},
                        {"quality", quality_json(frame.quality)}}
      .dump();
}

}  // namespace echoslice::daemon
