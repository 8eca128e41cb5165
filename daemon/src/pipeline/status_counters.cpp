// The daemon's counters gathered into a DaemonStatus (daemon_status.hpp), the rates of each
// status interval, and the status line of the log.

#include <fstream>
#include <tuple>

#include "pipeline/live_daemon_impl.hpp"

namespace echoslice::daemon {

// Everything but the rates and the HTTP side.
DaemonStatus LiveDaemon::Impl::counts() {
  DaemonStatus s;
  s.uptime_s = seconds_between(started, Clock::now());
  s.queued = queue.size();
  {
    std::lock_guard lock(stats_mutex);
    s.renderer = renderer_name;
    s.stored = stored;
    s.refused = refused + refused_on_arrival.load();
    s.superseded = superseded;
    s.live_scans = live_scans;
    s.frames = frame_count;
    s.scans_without_own_frame = scans_without_own_frame;
    s.last_render_ms = last_render_ms;
    s.quality = last_quality;
    s.frames_at_level = frames_at_level;
    s.full_quality_ms = full_quality_ms;
    s.newest_scan_time_s = newest_scan_time_s;
    s.rendered_settings_version = rendered_settings_version;
    s.view = view;
    s.schools = schools;
    if (last_stored_at) s.newest_scan_age_s = seconds_between(*last_stored_at, Clock::now());
    s.reloads_applied = reloads_applied;
    s.reloads_failed = reloads_failed;
    s.last_reload_error = last_reload_error;
  }
  s.controls_json = controls.state_json();
  s.control_accepted = controls.accepted();
  s.control_refused = controls.refused();
  for (std::size_t i = 0; i < sources.size(); ++i) {
    const io::SourceCounters& c = sources[i]->counters();
    SourceStatus source;
    source.description = sources[i]->description();
    source.running = sources[i]->running();
    source.connections = c.connections.load();
    source.bytes = c.bytes.load();
    source.accepted = c.accepted.load();
    for (std::size_t r = 0; r < source.rejected.size(); ++r)
      source.rejected[r] = c.rejected[r].load();
    source.rejected_total = c.rejected_total();
    source.listens = c.listens;
    source.connections_open = c.connections_open.load();
    source.connections_refused = c.connections_refused.load();
    source.connections_idle_closed = c.connections_idle_closed.load();
    source.accept_failures = c.accept_failures.load();
    source.reassembles = c.reassembles;
    source.reassembly_bytes = c.reassembly_bytes.load();
    source.reassembly_scans = c.reassembly_scans.load();
    if (stages[i]) {
      source.filtered = stages[i]->filtered();
      source.mean_filter_ms = stages[i]->mean_filter_ms();
    }
    s.sources.push_back(source);
  }
  return s;
}

// The rates since the previous call, which starts the next interval.
DaemonStatus LiveDaemon::Impl::status() {
  DaemonStatus s = counts();
  const auto now = Clock::now();
  std::lock_guard lock(rates_mutex);
  const double elapsed = std::max(1e-6, seconds_between(previous_at, now));
  previous_counts.resize(sources.size());
  last_rates.resize(sources.size());
  for (std::size_t i = 0; i < s.sources.size(); ++i) {
    SourceStatus& source = s.sources[i];
    source.accepted_per_s =
        static_cast<double>(source.accepted - previous_counts[i].first) / elapsed;
    source.megabytes_per_s =
        static_cast<double>(source.bytes - previous_counts[i].second) / elapsed / 1e6;
    previous_counts[i] = {source.accepted, source.bytes};
    last_rates[i] = {source.accepted_per_s, source.megabytes_per_s};
  }
  s.frames_per_s = static_cast<double>(s.frames - previous_frames) / elapsed;
  last_frames_per_s = s.frames_per_s;
  previous_frames = s.frames;
  previous_at = now;
  add_server_status(s);
  return s;
}

void LiveDaemon::Impl::add_server_status(DaemonStatus& s) const {
  const auto [h, f, v] = [this] {
    std::lock_guard lock(servers_mutex);
    return std::tuple(http.get(), frame_stream.get(), video.get());
  }();
  if (h) s.http = h->status();
  if (f) s.frame_stream = f->status();
  if (v) s.video = v->status();
}

// The rates of the last interval; the interval is left alone.
DaemonStatus LiveDaemon::Impl::snapshot() {
  DaemonStatus s = counts();
  std::lock_guard lock(rates_mutex);
  for (std::size_t i = 0; i < s.sources.size() && i < last_rates.size(); ++i) {
    s.sources[i].accepted_per_s = last_rates[i].first;
    s.sources[i].megabytes_per_s = last_rates[i].second;
  }
  s.frames_per_s = last_frames_per_s;
  add_server_status(s);
  return s;
}

void LiveDaemon::Impl::report_status() {
  const DaemonStatus s = status();
  spdlog::info("{}", status_line(s));
  if (config.status_file.empty()) return;
  const io::Status written = replace_file(config.status_file, [&](const auto& path) -> io::Status {
    std::ofstream out(path);
    out << status_json(s);
    out.close();
    if (!out) return io::Error{fmt::format("{}: cannot write", path.string())};
    return io::Success{};
  });
  if (!written) spdlog::error("status file: {}", written.error().message);
}

}  // namespace echoslice::daemon
