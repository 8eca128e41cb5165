// `echoslice bench live` (live_bench.hpp). Each case runs a LiveDaemon with one source and
// no servers; a thread takes every frame it publishes. A scan's arrival is its place in the
// source's schedule (the synthetic source's k / rate, the replay's recorded time / speed)
// from the moment the daemon's constructor returned, which starts the sources last; its
// latency is the first frame showing it (newest scan time ≥ its own) less that arrival.

#include "bench/live_bench.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <nlohmann/json.hpp>

#include "echoslice/daemon/config/daemon_config.hpp"
#include "echoslice/daemon/pipeline/live_daemon.hpp"
#include "echoslice/io/core/image_metrics.hpp"
#include "echoslice/io/recordings/recording.hpp"
#include "echoslice/io/sources/synthetic_source.hpp"
#include "echoslice/io/survey/survey_writer.hpp"
#include "echoslice/io/synthetic/synthetic_survey.hpp"
#include "echoslice/render/core/frame_quality.hpp"
#include "echoslice/render/headless_context.hpp"
#include "echoslice/render/volume_renderer.hpp"

namespace echoslice::cli {

using namespace echoslice::daemon;

namespace {

using Clock = std::chrono::steady_clock;

double percentile(std::vector<double> values, double p) {
  if (values.empty()) return 0.0;
  std::sort(values.begin(), values.end());
  const auto i = static_cast<std::size_t>(std::ceil(p * static_cast<double>(values.size())) - 1);
  return values[std::min(values.size() - 1, i)];
}

struct Seen {
  std::shared_ptr<const Frame> frame;
  Clock::time_point at;
};

struct CaseReport {
  std::string name;
  double scan_rate_hz = 0.0;
  std::uint64_t frames = 0;
  double frames_per_s = 0.0;
  double latency_p50_ms = 0.0, latency_p99_ms = 0.0;
  std::uint64_t scans = 0;
  double own_frame_share = 0.0;
  std::map<std::uint32_t, std::uint64_t> levels;
  std::vector<double> psnr;
  std::vector<std::uint32_t> psnr_levels;
  std::uint32_t reproduced = 0;  // sampled frames rendered again bit for bit at their level
  double full_quality_ms = 0.0;
};

// Runs one case: the daemon for `seconds`, then the sampled frames again from `scans` (all
// the case's scans in order; arrival(ts) in seconds after the start).
CaseReport run_case(const std::string& name, DaemonConfig config, const BenchLiveOptions& options,
                    const std::vector<io::Scan>& scans,
                    const std::function<double(double)>& arrival_s, double scan_rate_hz) {
  CaseReport report;
  report.name = name;
  report.scan_rate_hz = scan_rate_hz;
  std::vector<Seen> seen;
  Clock::time_point start;
  {
    LiveDaemon daemon(config);
    start = Clock::now();
    std::atomic<bool> done{false};
    std::thread collector([&] {
      std::uint64_t after = 0;
      while (!done.load()) {
        auto frame = daemon.frames().wait_newer(after, std::chrono::milliseconds(100));
        if (!frame) continue;
        after = frame->number;
        seen.push_back({std::move(frame), Clock::now()});
      }
    });
    std::this_thread::sleep_for(std::chrono::duration<double>(options.seconds));
    done.store(true);
    collector.join();
    daemon.stop();
    const DaemonStatus status = daemon.snapshot();
    report.full_quality_ms = status.full_quality_ms;
  }
  if (seen.empty()) throw std::runtime_error(name + ": no frame was rendered");
  // Frames/s after the first 5 s (the store filling, the controller's first estimates).
  const double warm_up_s = std::min(5.0, options.seconds / 4.0);
  std::uint64_t counted = 0;
  for (const Seen& s : seen) {
    const double t = std::chrono::duration<double>(s.at - start).count();
    if (t >= warm_up_s) ++counted;
    ++report.levels[s.frame->quality.level];
  }
  report.frames = seen.size();
  report.frames_per_s = static_cast<double>(counted) / (options.seconds - warm_up_s);
  // Latency and own frames of every scan that arrived before the last frame.
  std::vector<double> latencies;
  std::uint64_t own = 0;
  std::size_t f = 0;
  for (const io::Scan& scan : scans) {
    const double arrived = arrival_s(scan.timestamp_s);
    if (arrived > options.seconds) break;
    while (f < seen.size() && seen[f].frame->newest_scan_time_s < scan.timestamp_s - 1e-9) ++f;
    if (f == seen.size()) break;
    latencies.push_back(
        1e3 *
        (std::chrono::duration<double>(seen[f].frame->rendered_at - start).count() - arrived));
    own += std::abs(seen[f].frame->newest_scan_time_s - scan.timestamp_s) < 1e-9 ? 1 : 0;
  }
  report.scans = latencies.size();
  report.latency_p50_ms = percentile(latencies, 0.5);
  report.latency_p99_ms = percentile(latencies, 0.99);
  report.own_frame_share =
      latencies.empty() ? 0.0 : static_cast<double>(own) / static_cast<double>(latencies.size());

  // Budgeted frames from the last 40 % of the run (the store full, or nearly), evenly spread,
  // rendered again: at their own level (which must give the same pixels: the reference is
  // of the same scans and settings) and at level 0.
  std::vector<const Frame*> sampled;
  std::vector<const Frame*> late;
  for (const Seen& s : seen) {
    if (std::chrono::duration<double>(s.at - start).count() >= 0.6 * options.seconds &&
        !s.frame->quality.exact()) {
      late.push_back(s.frame.get());
    }
  }
  for (std::uint32_t i = 0; i < options.psnr_frames && !late.empty(); ++i) {
    sampled.push_back(late[i * late.size() / options.psnr_frames]);
  }
  sampled.erase(std::unique(sampled.begin(), sampled.end()), sampled.end());
  if (!sampled.empty()) {
    const auto context = render::HeadlessContext::create();
    const RenderOptions& r = config.render;
    render::VolumeRenderer renderer(r.capacity.value_or(256), r.time_to_live_s, r.tile_grid,
                                    r.near_field, r.seabed);
    std::size_t next = 0;
    for (const Frame* frame : sampled) {
      while (next < scans.size() && scans[next].timestamp_s <= frame->newest_scan_time_s + 1e-9) {
        (void)renderer.insert(scans[next++]);  // as the daemon's store took them
      }
      const io::RgbaImage again =
          renderer.render(render::at_quality_level(frame->settings, frame->quality.level));
      report.reproduced += again.pixels == frame->image.pixels ? 1 : 0;
      const io::RgbaImage full = renderer.render(frame->settings);
      report.psnr.push_back(io::psnr_db(frame->image, full));
      report.psnr_levels.push_back(frame->quality.level);
    }
  }
  return report;
}

DaemonConfig pinned_config(const BenchLiveOptions& options) {
  DaemonConfig config = default_daemon_config();
  config.render.capacity = 256;
  config.render.settings.width = options.width;
  config.render.settings.height = options.height;
  config.render.settings.light.enabled = true;
  config.max_frame_rate_hz = 10.0;
  config.frame_budget_ms = options.budget_ms;
  config.status_interval_s = 0.0;
  config.frame_file.clear();
  config.http.enabled = false;
  return config;
}

nlohmann::json report_json(const CaseReport& r) {
  nlohmann::json levels = nlohmann::json::object();
  for (const auto& [level, n] : r.levels) levels[std::to_string(level)] = n;
  return {{"case", r.name},
          {"scan_rate_hz", r.scan_rate_hz},
          {"frames", r.frames},
          {"frames_per_s", r.frames_per_s},
          {"scans", r.scans},
          {"latency_p50_ms", r.latency_p50_ms},
          {"latency_p99_ms", r.latency_p99_ms},
          {"own_frame_share", r.own_frame_share},
          {"levels", levels},
          {"psnr_db", r.psnr},
          {"psnr_levels", r.psnr_levels},
          {"reproduced", r.reproduced},
          {"full_quality_ms", r.full_quality_ms}};
}

void print_report(const CaseReport& r) {
  std::string levels;
  for (const auto& [level, n] : r.levels) levels += fmt::format(" {}:{}", level, n);
  fmt::print("  {:<34} {:>6.1f} {:>8.1f} {:>8.1f} {:>7.1f} %   levels{}\n", r.name, r.frames_per_s,
             r.latency_p50_ms, r.latency_p99_ms, 100.0 * r.own_frame_share, levels);
  std::string psnr;
  for (std::size_t i = 0; i < r.psnr.size(); ++i) {
    psnr += fmt::format(" {:.1f} (level {})", r.psnr[i], r.psnr_levels[i]);
  }
  fmt::print(
      "  {:<34} PSNR against full quality, dB:{}; reproduced {} of {}; full-quality "
      "frame ≈ {:.0f} ms\n",
      "", psnr, r.reproduced, r.psnr.size(), r.full_quality_ms);
}

}  // namespace

int run_bench_live(const BenchLiveOptions& options) {
  try {
    spdlog::set_level(spdlog::level::warn);
    std::vector<CaseReport> reports;

    // 1. The default synthetic survey live, 10 pings/s.
    {
      DaemonConfig config = pinned_config(options);
      SyntheticSourceConfig synthetic;  // the live defaults: 600 a lap, 10 pings/s, seed 1
      config.sources.push_back({"bench live", synthetic, std::nullopt});
      const io::SyntheticScans live(synthetic.options);
      std::vector<io::Scan> scans;
      const auto count = static_cast<std::uint64_t>(options.seconds * live.rate_hz()) + 1;
      for (std::uint64_t k = 0; k < count; ++k) scans.push_back(live.scan(k));
      const double t0 = live.first_timestamp_s();
      reports.push_back(run_case(
          "synthetic sonar live, 10 pings/s", config, options, scans,
          [t0](double ts) { return ts - t0; }, live.rate_hz()));
    }
    // 2. The same survey written to disk and replayed at twice its pace.
    {
      io::SyntheticOptions survey_options;
      survey_options.kind = io::SyntheticKind::Sonar;
      survey_options.pings = 600;
      survey_options.seed = 1;
      survey_options.track = io::SyntheticTrack::Loop;
      survey_options.stabilised = true;
      const io::SyntheticSurvey survey(survey_options);
      const std::filesystem::path dir =
          std::filesystem::temp_directory_path() /
          fmt::format("echoslice-bench-live-{}",
                      std::chrono::steady_clock::now().time_since_epoch().count());
      io::SurveyWriterOptions writer_options;
      auto writer = io::SurveyWriter::create(dir, survey.manifest(), writer_options);
      if (!writer) throw std::runtime_error(writer.error().message);
      for (std::uint32_t i = 0; i < survey.size(); ++i) {
        if (io::Status ok = writer->write(survey.scan(i)); !ok) {
          throw std::runtime_error(ok.error().message);
        }
      }
      auto recording = io::open_recording(dir);
      if (!recording) throw std::runtime_error(recording.error().message);
      std::vector<io::Scan> scans;
      (void)recording->read([&](io::Scan&& s) { scans.push_back(std::move(s)); });
      if (scans.size() < 2) throw std::runtime_error("the written survey reads back empty");
      const double own_rate = static_cast<double>(scans.size() - 1) /
                              (scans.back().timestamp_s - scans.front().timestamp_s);
      const double speed = 20.0 / own_rate;
      DaemonConfig config = pinned_config(options);
      ReplaySourceConfig replay;
      replay.path = dir;
      replay.options.speed = speed;
      config.sources.push_back({"bench live", replay, std::nullopt});
      const double t0 = scans.front().timestamp_s;
      reports.push_back(run_case(
          fmt::format("survey replayed, {:.0f} pings/s", own_rate * speed), config, options, scans,
          [t0, speed](double ts) { return (ts - t0) / speed; }, own_rate * speed));
      std::error_code ec;
      std::filesystem::remove_all(dir, ec);
    }

    fmt::print(
        "echoslice bench live — echosliced's pipeline in process, {}×{} shaded, store of 256, "
        "daemon.max_frame_rate_hz 10, daemon.frame_budget_ms {}\n",
        options.width, options.height,
        options.budget_ms ? fmt::format("{:g}", *options.budget_ms) : std::string("auto (100)"));
    fmt::print("  {:<34} {:>6} {:>8} {:>8} {:>9}\n", "case", "fps", "p50 ms", "p99 ms", "own");
    nlohmann::json all = nlohmann::json::array();
    for (const CaseReport& r : reports) {
      print_report(r);
      all.push_back(report_json(r));
    }
    if (options.json) {
      std::ofstream out(*options.json);
      out << nlohmann::json{{"cases", all}}.dump(2) << "\n";
      if (!out) throw std::runtime_error("cannot write " + options.json->string());
    }
    return 0;
  } catch (const std::exception& error) {
    fmt::print(stderr, "echoslice bench live: {}\n", error.what());
    return 1;
  }
}

}  // namespace echoslice::cli
