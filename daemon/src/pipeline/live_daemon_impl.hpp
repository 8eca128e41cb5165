#pragma once
// The live daemon's state, shared by the files that each do one part of it: wiring and the
// stop order (live_daemon.cpp), the render thread (render_worker.cpp), the frame file
// (frame_file_writer.cpp), counters and rates (status_counters.cpp). Private to the daemon.

#include <atomic>
#include <chrono>
#include <filesystem>
#include <functional>
#include <future>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include <spdlog/spdlog.h>
#include <nlohmann/json.hpp>

#include "echoslice/daemon/pipeline/live_daemon.hpp"
#include "echoslice/daemon/serve/frame_stream_server.hpp"
#include "echoslice/daemon/serve/http_server.hpp"
#include "echoslice/daemon/serve/video/video_streamer.hpp"
#include "echoslice/filter/filter_stage.hpp"
#include "echoslice/io/core/scan_queue.hpp"
#include "echoslice/io/sources/scan_source.hpp"
#include "echoslice/reconstruction/school_detection.hpp"
#include "echoslice/render/core/camera_follow.hpp"
#include "echoslice/render/core/view_defaults.hpp"
#include "echoslice/render/volume_renderer.hpp"

namespace echoslice::daemon {

using Clock = std::chrono::steady_clock;

// A scene is still (its frame refined to the configured image) after this long without a
// new scan or a change of the settings, and at least three frame periods.
inline constexpr std::chrono::milliseconds kStillAfter{500};

inline double seconds_between(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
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
inline bool worth_a_log_line(std::uint64_t nth) { return nth <= 10 || (nth & (nth - 1)) == 0; }

// Writes `file` through `write` into a partial file beside it, renamed over it: a reader never
// sees a partial file, also when the daemon is killed mid-write (frame_file_writer.cpp).
io::Status replace_file(const std::filesystem::path& file,
                        const std::function<io::Status(const std::filesystem::path&)>& write);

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
  render::FrameQuality last_quality;           // the newest frame's
  std::vector<std::uint64_t> frames_at_level;  // frames rendered at each level
  double full_quality_ms = 0.0;
  double newest_scan_time_s = 0.0;
  std::uint64_t rendered_settings_version = 0;
  std::optional<Clock::time_point> last_stored_at;
  std::optional<ViewStatus> view;  // of the newest frame rendered
  SchoolsStatus schools;           // of the school detector, after the newest batch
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

  // The last consumers: handed over after the sources started (serve), stopped first. The
  // pointers are set while the HTTP threads may read the status: under the mutex.
  mutable std::mutex servers_mutex;
  std::unique_ptr<HttpServer> http;
  std::unique_ptr<FrameStreamServer> frame_stream;
  std::unique_ptr<VideoStreamer> video;
  // The servers' status, those handed over so far.
  void add_server_status(DaemonStatus& s) const;

  explicit Impl(DaemonConfig c)
      : config(std::move(c)), queue(config.queue_capacity), controls(config.render) {}

  // The render thread (render_worker.cpp): store, frames, controls between frames.
  void take_controls(ControlledSettings& current, render::VolumeRenderer& renderer);
  // Returns whether the frame follows.
  bool follow_newest_scans(const render::ViewChoices& choices,
                           const render::VolumeRenderer& renderer, render::CameraFollower& follower,
                           render::RenderSettings& settings);
  void render_loop(std::promise<void>& ready);
  // School detection (render thread): one stored scan; the status and the open schools.
  void detect_schools(const io::Scan& scan, const reconstruction::StoredScan& kept,
                      const render::ViewChoices& choices);
  SchoolsStatus school_status() const;
  std::string open_schools_json() const;
  std::vector<render::SchoolLabel> labels_in_view(const reconstruction::ScanStore& store) const;
  reconstruction::SchoolDetector school_detector;  // render thread
  SchoolsStatus school_counts;                     // render thread: the totals
  std::optional<io::DbScale> school_db;
  nlohmann::json pending_school_events = nlohmann::json::array();  // since the last frame
  static constexpr std::size_t kMaxPendingSchoolEvents = 256;
  // The frame-file thread (frame_file_writer.cpp).
  void frame_file_loop();
  // Counters and rates (status_counters.cpp): everything but the rates and the HTTP side;
  // with the rates since the previous call, which starts the next interval; with the last
  // interval's rates, leaving it alone; and the status line of the log.
  DaemonStatus counts();
  DaemonStatus status();
  DaemonStatus snapshot();
  void report_status();
};

}  // namespace echoslice::daemon
