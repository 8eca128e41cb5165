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
#include "echoslice/filter/filter_stage.hpp"
#include "echoslice/io/core/scan_queue.hpp"
#include "echoslice/reconstruction/store_admission.hpp"
#include "echoslice/render/headless_context.hpp"
#include "echoslice/render/volume_renderer.hpp"
#include "source_factory.hpp"

namespace echoslice::daemon {

namespace {

using Clock = std::chrono::steady_clock;

double seconds_between(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

// Written beside the target and renamed over it, so a reader never sees a partial file
// (also when the daemon is killed mid-write). The extension stays last: OpenImageIO picks
// the format by it.
std::filesystem::path partial_name(const std::filesystem::path& file) {
  return file.parent_path() /
         fmt::format(".{}.partial{}", file.stem().string(), file.extension().string());
}

io::Status replace_file(const std::filesystem::path& file,
                        const std::function<io::Status(const std::filesystem::path&)>& write) {
  const std::filesystem::path partial = partial_name(file);
  if (io::Status written = write(partial); !written) return written;
  std::error_code ec;
  std::filesystem::rename(partial, file, ec);
  if (ec) {
    return io::Error{fmt::format("{}: cannot replace: {}", file.string(), ec.message())};
  }
  return io::Success{};
}

// Rejections are logged, but a flood of bad input must not flood the log: at most this many
// lines a second, then one line saying how many were left out (the counters have them all).
class RejectionLog {
 public:
  void report(const std::string& source, const io::Rejected& rejected) {
    std::lock_guard lock(mutex_);
    const auto now = Clock::now();
    if (now - window_start_ > std::chrono::seconds(1)) {
      if (suppressed_ > 0) spdlog::warn("{} more rejections not logged", suppressed_);
      window_start_ = now;
      in_window_ = 0;
      suppressed_ = 0;
    }
    if (++in_window_ > kLinesPerSecond) {
      ++suppressed_;
      return;
    }
    spdlog::warn("{}: rejected ({}): {}", source, io::to_string(rejected.reason), rejected.message);
  }

 private:
  static constexpr int kLinesPerSecond = 20;
  std::mutex mutex_;
  Clock::time_point window_start_ = Clock::now();
  int in_window_ = 0;
  std::uint64_t suppressed_ = 0;
};

// Refusals are logged for the 1st to 10th, then the 16th, 32nd, …: a flood stays readable,
// the counters have every one.
bool worth_a_log_line(std::uint64_t nth) { return nth <= 10 || (nth & (nth - 1)) == 0; }

}  // namespace

struct LiveDaemon::Impl {
  DaemonConfig config;
  io::ScanQueue queue;
  RejectionLog rejection_log;
  std::vector<std::unique_ptr<io::ScanSource>> sources;
  // sources[i]'s filter stage, or null: the source hands over to `queue` directly.
  std::vector<std::unique_ptr<filter::FilterStage>> stages;
  LatestFrame frames;
  Controls controls;
  const Clock::time_point started = Clock::now();

  std::atomic<bool> stopping{false};
  std::atomic<bool> render_failed{false};
  std::thread render_thread;
  std::thread frame_file_thread;

  // Written by the render thread, read for status.
  mutable std::mutex stats_mutex;
  std::string renderer_name;
  std::uint64_t stored = 0;  // superseded ones included
  std::uint64_t refused = 0;
  std::uint64_t superseded = 0;  // stored and evicted in the queue, before any frame
  std::uint32_t live_scans = 0;
  std::uint64_t frame_count = 0;
  std::uint64_t scans_without_own_frame = 0;
  double last_render_ms = 0.0;
  double newest_scan_time_s = 0.0;
  std::uint64_t rendered_settings_version = 0;
  std::optional<Clock::time_point> last_stored_at;
  std::uint64_t reloads_applied = 0;
  std::uint64_t reloads_failed = 0;
  std::string last_reload_error;

  // Refused by the store's rule as they arrived (on the IO threads, under the queue's lock).
  std::atomic<std::uint64_t> refused_on_arrival{0};

  // The status interval's previous counters, for rates.
  std::mutex rates_mutex;
  Clock::time_point previous_at = started;
  std::vector<std::pair<std::uint64_t, std::uint64_t>> previous_counts;  // accepted, bytes
  std::uint64_t previous_frames = 0;
  std::vector<std::pair<double, double>> last_rates;  // accepted/s, MB/s
  double last_frames_per_s = 0.0;

  // The last consumer: started after the sources, stopped first.
  std::unique_ptr<HttpServer> http;
  std::unique_ptr<FrameStreamServer> frame_stream;

  explicit Impl(DaemonConfig c)
      : config(std::move(c)), queue(config.queue_capacity), controls(config.render) {}

  // A control command's new settings, taken between frames. A capacity the context cannot
  // hold is refused here (the GL limit is known only on this thread) and the old one kept.
  void take_controls(ControlledSettings& current, render::VolumeRenderer& renderer) {
    std::optional<ControlledSettings> newer = controls.newer_than(current.version);
    if (!newer) return;
    if (newer->capacity != current.capacity) {
      try {
        renderer.set_capacity(newer->capacity);
        queue.set_superseding_keep(newer->capacity);
        spdlog::info("control: store capacity {} → {} scans", current.capacity, newer->capacity);
      } catch (const std::exception& error) {
        spdlog::error("control: store.capacity {} refused: {}", newer->capacity, error.what());
        newer->capacity = current.capacity;
      }
    }
    current = std::move(*newer);
  }

  void render_loop(std::promise<void>& ready) {
    std::unique_ptr<render::HeadlessContext> context;
    std::unique_ptr<render::VolumeRenderer> renderer;
    const std::uint32_t capacity = config.render.capacity.value_or(256);
    try {
      context = render::HeadlessContext::create();
      renderer = std::make_unique<render::VolumeRenderer>(capacity, config.render.time_to_live_s,
                                                          config.render.tile_grid);
      std::lock_guard lock(stats_mutex);
      renderer_name = context->renderer();
    } catch (...) {
      ready.set_exception(std::current_exception());
      return;
    }
    // The store's rule judges each scan as it is queued, so the queue knows which scans the
    // store will keep and lets go of those it would evict unseen while a frame renders (on
    // llvmpipe a frame holds this thread for all of its time): a slow frame costs frames,
    // never ingest speed, and the queue holds at most a store's worth.
    queue.supersede_beyond(capacity, [this, admission = reconstruction::StoreAdmission(
                                                render::VolumeRenderer::largest_scan_side())](
                                         const io::Scan& scan) mutable {
      const io::Status admitted = admission.admit(scan);
      if (!admitted) {
        const std::uint64_t n = refused_on_arrival.fetch_add(1) + 1;
        if (worth_a_log_line(n)) {
          spdlog::warn("store refused a scan ({} refused on arrival so far): {}", n,
                       admitted.error().message);
        }
      }
      return static_cast<bool>(admitted);
    });
    ready.set_value();
    const auto frame_period = std::chrono::duration_cast<Clock::duration>(
        std::chrono::duration<double>(1.0 / config.max_frame_rate_hz));
    Clock::time_point next_frame = Clock::now();
    std::uint64_t scans_since_frame = 0;
    std::uint64_t refusals_logged = 0;
    ControlledSettings current{config.render.settings, capacity, 0};
    // Rendered, its pixels on their way back (VolumeRenderer::render_async): published as soon
    // as the GPU is done, while the thread waits for scans in short steps meanwhile.
    std::shared_ptr<Frame> in_flight;
    Clock::time_point in_flight_since;
    const auto publish_in_flight = [&] {
      in_flight->image = std::move(*renderer->collect_frame());
      in_flight->rendered_at = Clock::now();
      in_flight->render_ms = 1e3 * seconds_between(in_flight_since, in_flight->rendered_at);
      {
        std::lock_guard lock(stats_mutex);
        in_flight->number = ++frame_count;
        last_render_ms = in_flight->render_ms;
      }
      frames.publish(std::move(in_flight));
    };
    // What is queued into the store, counted (the superseded too); returns how many.
    const auto take_queued = [&](std::chrono::milliseconds wait) -> std::uint64_t {
      const std::vector<io::Scan> batch = queue.take_all(wait);
      const std::uint64_t let_go = queue.take_superseded();
      if (let_go > 0) {
        std::lock_guard lock(stats_mutex);
        stored += let_go;
        superseded += let_go;
      }
      if (batch.empty()) return let_go;
      const std::vector<io::Status> inserted = renderer->insert_batch(batch);
      std::uint64_t ok = 0;
      for (const io::Status& status : inserted) {
        if (status) {
          ++ok;
        } else if (worth_a_log_line(++refusals_logged)) {
          spdlog::warn("store refused a scan ({} refused so far): {}", refusals_logged,
                       status.error().message);
        }
      }
      std::lock_guard lock(stats_mutex);
      stored += ok;
      refused += inserted.size() - ok;
      live_scans = static_cast<std::uint32_t>(renderer->store().live_layers().size());
      if (ok > 0) {
        newest_scan_time_s = renderer->store().newest().timestamp_s;  // a refused one is not
        last_stored_at = Clock::now();
      }
      return let_go + ok;
    };
    try {
      while (!stopping.load()) {
        if (in_flight && renderer->frame_ready()) publish_in_flight();
        take_controls(current, *renderer);
        // A frame is due when scans arrived or a command changed the settings since the last.
        const bool settings_changed = current.version != rendered_settings_version;
        // Wait for scans, but not past the next frame when one is already due.
        const auto wait = in_flight ? std::chrono::milliseconds(1)
                          : scans_since_frame > 0 || settings_changed
                              ? std::chrono::duration_cast<std::chrono::milliseconds>(
                                    std::max(Clock::duration::zero(), next_frame - Clock::now()))
                              : std::chrono::milliseconds(100);
        scans_since_frame += take_queued(std::max(wait, std::chrono::milliseconds(1)));
        if (in_flight || (scans_since_frame == 0 && !settings_changed) ||
            Clock::now() < next_frame) {
          continue;
        }
        if (config.render_delay_s > 0.0) {  // fault injection: a slow GPU
          std::this_thread::sleep_for(std::chrono::duration<double>(config.render_delay_s));
        }
        const auto begin = Clock::now();
        auto frame = std::make_shared<Frame>();
        renderer->render_async(current.settings);
        frame->camera = current.settings.camera.value_or(render::default_camera(
            renderer->live_bounds(),
            static_cast<double>(current.settings.width) / current.settings.height));
        frame->settings_version = current.version;
        const reconstruction::ScanStore& store = renderer->store();
        const std::vector<std::uint32_t> live = store.live_layers();
        frame->scans = static_cast<std::uint32_t>(live.size());
        if (!live.empty()) {
          frame->oldest_scan_time_s = store.layer(live.front()).timestamp_s;
          frame->newest_scan_time_s = store.layer(live.back()).timestamp_s;
        }
        {
          std::lock_guard lock(stats_mutex);
          if (scans_since_frame > 0) scans_without_own_frame += scans_since_frame - 1;
          rendered_settings_version = current.version;
        }
        in_flight = std::move(frame);
        in_flight_since = begin;
        scans_since_frame = 0;
        next_frame = std::max(next_frame + frame_period, begin);
      }
      if (in_flight) publish_in_flight();  // a clean stop publishes the last frame rendered
      // And keeps every scan a source accepted: what is queued until stop() has stopped the
      // sources and closes the queue enters the store (the status counts it), though no frame
      // shows it. Once the queue is closed and empty nothing more can arrive.
      std::uint64_t drained = 0;
      for (;;) {
        const bool closed = queue.closed();
        const std::uint64_t taken = take_queued(std::chrono::milliseconds(10));
        if (taken == 0 && closed && queue.size() == 0) break;
        drained += taken;
      }
      if (drained > 0) spdlog::info("stop: {} queued scans entered the store", drained);
    } catch (const std::exception& error) {
      spdlog::error("render thread stopped: {}", error.what());
      render_failed.store(true);
      queue.close();  // nothing takes scans now: producers must not wait for room
    }
  }

  void frame_file_loop() {
    std::uint64_t written = 0;
    Clock::time_point last_write{};
    const auto interval = std::chrono::duration_cast<Clock::duration>(
        std::chrono::duration<double>(config.frame_file_interval_s));
    while (!stopping.load()) {
      const auto frame = frames.wait_newer(written, std::chrono::milliseconds(200));
      if (!frame) continue;
      if (Clock::now() - last_write < interval) {
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
        continue;  // the newest frame at the end of the interval is the one written
      }
      const io::Status status = replace_file(
          config.frame_file, [&](const auto& path) { return io::write_image(path, frame->image); });
      if (!status) spdlog::error("frame file: {}", status.error().message);
      written = frame->number;
      last_write = Clock::now();
    }
    // A clean stop leaves the last frame in the file, not one up to an interval older.
    if (const auto last = frames.latest(); last && last->number > written) {
      const io::Status status = replace_file(
          config.frame_file, [&](const auto& path) { return io::write_image(path, last->image); });
      if (!status) spdlog::error("frame file: {}", status.error().message);
    }
  }

  // Everything but the rates and the HTTP side.
  DaemonStatus counts() {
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
      s.newest_scan_time_s = newest_scan_time_s;
      s.rendered_settings_version = rendered_settings_version;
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
  DaemonStatus status() {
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
    if (http) s.http = http->status();
    if (frame_stream) s.frame_stream = frame_stream->status();
    return s;
  }

  // The rates of the last interval; the interval is left alone.
  DaemonStatus snapshot() {
    DaemonStatus s = counts();
    std::lock_guard lock(rates_mutex);
    for (std::size_t i = 0; i < s.sources.size() && i < last_rates.size(); ++i) {
      s.sources[i].accepted_per_s = last_rates[i].first;
      s.sources[i].megabytes_per_s = last_rates[i].second;
    }
    s.frames_per_s = last_frames_per_s;
    if (frame_stream) s.frame_stream = frame_stream->status();
    return s;
  }

  void report_status() {
    const DaemonStatus s = status();
    spdlog::info("{}", status_line(s));
    if (config.status_file.empty()) return;
    const io::Status written =
        replace_file(config.status_file, [&](const auto& path) -> io::Status {
          std::ofstream out(path);
          out << status_json(s);
          out.close();
          if (!out) return io::Error{fmt::format("{}: cannot write", path.string())};
          return io::Success{};
        });
    if (!written) spdlog::error("status file: {}", written.error().message);
  }
};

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
  // Before the HTTP server, whose threads read its status.
  if (d.config.frame_stream.enabled) {
    FrameStreamConfig stream = d.config.frame_stream;
    stream.jpeg_quality = d.config.http.jpeg_quality;
    try {
      d.frame_stream = std::make_unique<FrameStreamServer>(stream, d.frames);
    } catch (...) {
      stop();
      throw;
    }
    spdlog::info("frame stream on {} ({} by default)", d.frame_stream->status().address,
                 to_string(stream.format));
  }
  if (d.config.http.enabled) {
    try {
      d.http = std::make_unique<HttpServer>(
          d.config.http, d.frames, [&d] { return d.snapshot(); },
          [&d](std::string_view command) {
            const auto latest = d.frames.latest();
            return d.controls.apply(command, latest ? std::optional(latest->camera) : std::nullopt);
          },
          [&d](unsigned status, const std::string& why) { return d.controls.refuse(status, why); });
    } catch (...) {
      stop();
      throw;
    }
    spdlog::info("serving {}", d.http->url());
  }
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
  if (d.http) d.http->stop();
  if (d.frame_stream) d.frame_stream->stop();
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
DaemonStatus LiveDaemon::snapshot() const {
  DaemonStatus s = impl_->snapshot();
  if (impl_->http) s.http = impl_->http->status();
  return s;
}
LatestFrame& LiveDaemon::frames() { return impl_->frames; }
Controls& LiveDaemon::controls() { return impl_->controls; }
const DaemonConfig& LiveDaemon::config() const { return impl_->config; }

}  // namespace echoslice::daemon
