#include "echoslice/daemon/pipeline/live_daemon.hpp"

#include <atomic>
#include <exception>
#include <fstream>
#include <future>
#include <mutex>
#include <stdexcept>
#include <thread>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "echoslice/daemon/config/config_changes.hpp"
#include "echoslice/daemon/pipeline/descriptor_budget.hpp"
#include "echoslice/daemon/serve/frame_stream_server.hpp"
#include "echoslice/daemon/serve/http_server.hpp"
#include "pipeline/live_daemon_impl.hpp"
#include "source_factory.hpp"

namespace echoslice::daemon {

LiveDaemon::LiveDaemon(DaemonConfig config) : impl_(std::make_unique<Impl>(std::move(config))) {
  Impl& d = *impl_;
  // Before anything opens: a configuration whose connection limits cannot fit is refused.
  fit_descriptor_limit(descriptor_budget(d.config));
  std::promise<void> ready;
  auto started = ready.get_future();
  d.render_thread = std::thread([&d, &ready] { d.render_loop(ready); });
  try {
    started.get();  // the GL context and the store exist, or the reason they do not
  } catch (...) {
    d.render_thread.join();
    throw;
  }
  spdlog::info("rendering on {}, store of {} scans", d.renderer_name,
               d.config.render.capacity.value_or(256));
  try {
    std::vector<SourceConfig> sources = d.config.sources;
    if (sources.empty()) {
      SyntheticSourceConfig synthetic;
      synthetic.options.kind = d.config.default_kind;
      sources.push_back({"the default (no source configured)", synthetic, std::nullopt});
    }
    for (const SourceConfig& source : sources) {
      io::ScanQueue* hand_over = &d.queue;
      d.stages.push_back(nullptr);
      if (source.filter) {
        d.stages.back() = std::make_unique<filter::FilterStage>(*source.filter, d.queue);
        hand_over = &d.stages.back()->input();
      }
      d.sources.push_back(make_source(source, d.config, *hand_over,
                                      [&d](const std::string& name, const io::Rejected& r) {
                                        d.rejection_log.report(name, r);
                                      }));
      spdlog::info("source: {}{}", d.sources.back()->description(),
                   source.filter ? fmt::format(", speckle-filtered (streamline, {}° steps)",
                                               source.filter->angle_step_deg)
                                 : std::string());
    }
  } catch (...) {
    stop();
    throw;
  }
  if (!d.config.frame_file.empty()) {
    d.frame_file_thread = std::thread([&d] { d.frame_file_loop(); });
    spdlog::info("frames to {} (at most every {} s)", d.config.frame_file.string(),
                 d.config.frame_file_interval_s);
  }
}

void LiveDaemon::serve(std::unique_ptr<FrameStreamServer> frame_stream,
                       std::unique_ptr<HttpServer> http) {
  Impl& d = *impl_;
  std::lock_guard lock(d.servers_mutex);
  if (frame_stream) d.frame_stream = std::move(frame_stream);
  if (http) d.http = std::move(http);
}

void LiveDaemon::serve_video(std::unique_ptr<VideoStreamer> video) {
  Impl& d = *impl_;
  std::lock_guard lock(d.servers_mutex);
  d.video = std::move(video);
}

LiveDaemon::~LiveDaemon() { stop(); }

int LiveDaemon::run(const std::function<bool()>& should_stop) {
  Impl& d = *impl_;
  Clock::time_point next_status =
      Clock::now() + std::chrono::duration_cast<Clock::duration>(
                         std::chrono::duration<double>(d.config.status_interval_s));
  while (!should_stop() && !d.render_failed.load()) {
    if (d.config.run_for_s && seconds_between(d.started, Clock::now()) >= *d.config.run_for_s)
      break;
    if (d.config.status_interval_s > 0.0 && Clock::now() >= next_status) {
      d.report_status();
      next_status += std::chrono::duration_cast<Clock::duration>(
          std::chrono::duration<double>(d.config.status_interval_s));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  const bool failed = d.render_failed.load();
  stop();
  d.report_status();  // the final counts
  return failed ? 1 : 0;
}

void LiveDaemon::stop() {
  Impl& d = *impl_;
  if (d.stopping.exchange(true)) return;
  {
    // Not under the lock while they stop: their threads may be reading the status.
    std::unique_lock lock(d.servers_mutex);
    HttpServer* http = d.http.get();
    FrameStreamServer* frame_stream = d.frame_stream.get();
    VideoStreamer* video = d.video.get();
    lock.unlock();
    if (http) http->stop();
    if (frame_stream) frame_stream->stop();
    if (video) video->stop();
  }
  if (d.render_failed.load()) {
    // Nothing takes scans any more: the queues first, so that a source or stage blocked
    // handing one over returns to see its stop.
    d.queue.close();
    for (auto& stage : d.stages) {
      if (stage) stage->input().close();
    }
  }
  // Otherwise every scan a source accepted is kept: the render thread takes what is queued
  // into the store until the queue closes (render_loop), so a source waiting for room gets
  // it and stops, then each filter stage hands over what it holds; only then does the queue
  // close. A render thread that fails meanwhile closes the queue itself.
  for (auto& source : d.sources) source->stop();
  for (auto& stage : d.stages) {
    if (stage) stage->stop();
  }
  d.queue.close();
  if (d.render_thread.joinable()) d.render_thread.join();
  d.frames.close();
  if (d.frame_file_thread.joinable()) d.frame_file_thread.join();
}

std::vector<std::string> LiveDaemon::reload(const DaemonConfig& next, const std::string& origin) {
  Impl& d = *impl_;
  std::vector<std::string> kept = restart_only_changes(d.config, next);
  const std::uint64_t version = d.controls.reset(next.render);
  {
    std::lock_guard lock(d.stats_mutex);
    ++d.reloads_applied;
  }
  spdlog::info("reload: {}: render settings applied (settings version {})", origin, version);
  if (!kept.empty()) {
    std::string sections;
    for (const std::string& s : kept) sections += (sections.empty() ? "" : ", ") + s;
    spdlog::warn(
        "reload: {}: {} changed, which take effect only at a restart; the running "
        "values stay",
        origin, sections);
  }
  return kept;
}

void LiveDaemon::reload_failed(const std::string& why) {
  Impl& d = *impl_;
  {
    std::lock_guard lock(d.stats_mutex);
    ++d.reloads_failed;
    d.last_reload_error = why;
  }
  spdlog::error("reload refused, the configuration in force stays: {}", why);
}

DaemonStatus LiveDaemon::status() { return impl_->status(); }
DaemonStatus LiveDaemon::snapshot() const { return impl_->snapshot(); }
LatestFrame& LiveDaemon::frames() { return impl_->frames; }
Controls& LiveDaemon::controls() { return impl_->controls; }
const DaemonConfig& LiveDaemon::config() const { return impl_->config; }

}  // namespace echoslice::daemon
