#include "echoslice/daemon/pipeline/quality_json.hpp"

namespace echoslice::daemon {

nlohmann::json quality_json(const render::FrameQuality& q) {
  return {{"level", q.level},
          {"exact", q.exact()},
          {"planes", q.planes},
          {"render_scale", q.render_scale},
          {"shadow_divisor", q.shadow_divisor},
          {"planes_per_step", q.planes_per_step},
          {"refining", q.refining},
          {"budget_ms", q.budget_ms}};
}

}  // namespace echoslice::daemon
