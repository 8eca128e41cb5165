#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "echoslice/daemon/live_daemon.hpp"

namespace echoslice::daemon {

std::string status_json(const DaemonStatus& status) {
  nlohmann::json sources = nlohmann::json::array();
  for (const SourceStatus& s : status.sources) {
    nlohmann::json rejected = nlohmann::json::object();
    for (std::size_t i = 0; i < s.rejected.size(); ++i) {
      if (s.rejected[i] > 0) rejected[io::to_string(static_cast<io::FrameRejection>(i))] = s.rejected[i];
    }
    nlohmann::json entry = {{"source", s.description},
                       {"running", s.running},
                       {"connections", s.connections},
                       {"bytes", s.bytes},
                       {"accepted", s.accepted},
                       {"rejected", s.rejected_total},
                       {"rejected_by_reason", rejected},
                       {"accepted_per_s", s.accepted_per_s},
                       {"megabytes_per_s", s.megabytes_per_s}};
    if (s.filtered > 0) entry["filter"] = {{"filtered", s.filtered}, {"mean_ms", s.mean_filter_ms}};
    sources.push_back(entry);
  }
  const nlohmann::json json = {
      {"uptime_s", status.uptime_s},
      {"renderer", status.renderer},
      {"sources", sources},
      {"queue", {{"queued", status.queued}}},
      {"store",
       {{"stored", status.stored},
        {"refused", status.refused},
        {"live_scans", status.live_scans},
        {"newest_scan_time_s", status.newest_scan_time_s}}},
      {"frames",
       {{"rendered", status.frames},
        {"scans_without_own_frame", status.scans_without_own_frame},
        {"per_s", status.frames_per_s},
        {"last_render_ms", status.last_render_ms}}},
  };
  return json.dump(2) + "\n";
}

std::string status_line(const DaemonStatus& status) {
  std::string line = fmt::format(
      "{} scans live, {} stored, {} refused; {} frames ({:.1f}/s, last {:.0f} ms), {} scans "
      "shown only in a later frame",
      status.live_scans, status.stored, status.refused, status.frames, status.frames_per_s,
      status.last_render_ms, status.scans_without_own_frame);
  for (const SourceStatus& s : status.sources) {
    line += fmt::format(" | {}: {} accepted ({:.1f}/s, {:.2f} MB/s), {} rejected", s.description,
                        s.accepted, s.accepted_per_s, s.megabytes_per_s, s.rejected_total);
    if (s.filtered > 0) line += fmt::format(", filtered in {:.1f} ms", s.mean_filter_ms);
    if (!s.running) line += ", finished";
  }
  return line;
}

}  // namespace echoslice::daemon
