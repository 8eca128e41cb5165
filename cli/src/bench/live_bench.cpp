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
#include <limits>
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
#include "echoslice/io/core/rgba_image.hpp"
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
  struct Rung {
    std::uint32_t level = 0;
    double ms = 0.0;  // median of three renders
    double psnr_db = 0.0;
  };
  std::vector<Rung> ladder;  // with --ladder, the first case only
};

double median_render_ms(render::VolumeRenderer& renderer, const render::RenderSettings& settings,
                        io::RgbaImage& image) {
  std::vector<double> ms;
  for (int i = 0; i < 3; ++i) {
    const auto t = Clock::now();
    image = renderer.render(settings);
    ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t).count());
  }
  return percentile(ms, 0.5);
}

// Runs a daemon for `seconds` and hands each frame it publishes to `on_frame` (on a collector
// thread); `started` runs once its constructor returned (it starts the sources last). Returns
// the status after it stopped.
DaemonStatus run_daemon(const DaemonConfig& config, double seconds,
                        const std::function<void()>& started,
                        const std::function<void(std::shared_ptr<const Frame>)>& on_frame) {
  LiveDaemon daemon(config);
  if (started) started();
  std::atomic<bool> done{false};
  std::thread collector([&] {
    std::uint64_t after = 0;
    while (!done.load()) {
      auto frame = daemon.frames().wait_newer(after, std::chrono::milliseconds(100));
      if (!frame) continue;
      after = frame->number;
      on_frame(std::move(frame));
    }
  });
  std::this_thread::sleep_for(std::chrono::duration<double>(seconds));
  done.store(true);
  collector.join();
  daemon.stop();
  return daemon.snapshot();
}

// Runs one case: the daemon for `seconds`, then the sampled frames again from `scans` (all
// the case's scans in order; arrival(ts) in seconds after the start).
CaseReport run_case(const std::string& name, DaemonConfig config, const BenchLiveOptions& options,
                    const std::vector<io::Scan>& scans,
                    const std::function<double(double)>& arrival_s, double scan_rate_hz,
                    bool ladder) {
  CaseReport report;
  report.name = name;
  report.scan_rate_hz = scan_rate_hz;
  std::vector<Seen> seen;
  Clock::time_point start;
  const DaemonStatus status = run_daemon(
      config, options.seconds, [&] { start = Clock::now(); },
      [&](std::shared_ptr<const Frame> frame) {
        seen.push_back({std::move(frame), Clock::now()});
      });
  report.full_quality_ms = status.full_quality_ms;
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
    if (ladder) {
      const render::RenderSettings& configured = sampled.back()->settings;
      io::RgbaImage exact;
      io::RgbaImage image;
      const double exact_ms = median_render_ms(renderer, configured, exact);
      report.ladder.push_back({0, exact_ms, std::numeric_limits<double>::infinity()});
      for (std::uint32_t level = 1; level <= render::coarsest_quality_level(); ++level) {
        const double ms =
            median_render_ms(renderer, render::at_quality_level(configured, level), image);
        report.ladder.push_back({level, ms, io::psnr_db(image, exact)});
      }
    }
  }
  return report;
}

DaemonConfig pinned_config(const BenchLiveOptions& options) {
  DaemonConfig config = default_daemon_config();
  config.render.capacity = 256;
  config.render.tile_grid = options.tiles;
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

// A synthetic survey written to a fresh temporary directory (the caller removes it).
std::filesystem::path write_survey(const io::SyntheticOptions& options) {
  const io::SyntheticSurvey survey(options);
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
  return dir;
}

struct LapReport {
  std::string name;
  double period_s = 0.0;          // one lap at the replay's pace
  std::vector<double> median_ms;  // each whole lap's median frame time in its last quarter
  std::vector<std::uint64_t> frames;
};

// A short sweep replayed in a loop with the budget off, so that each frame's time is what its
// scans cost: a lap that piled onto the last would show as frame times growing lap by lap.
LapReport run_lap_case(const BenchLiveOptions& options) {
  io::SyntheticOptions sweep;
  sweep.kind = io::SyntheticKind::Ultrasound;
  sweep.pings = 80;
  sweep.seed = 1;
  const std::filesystem::path dir = write_survey(sweep);
  auto recording = io::open_recording(dir);
  if (!recording) throw std::runtime_error(recording.error().message);
  std::vector<io::Scan> scans;
  (void)recording->read([&](io::Scan&& s) { scans.push_back(std::move(s)); });
  if (scans.size() < 2) throw std::runtime_error("the written sweep reads back empty");
  const double interval = (scans.back().timestamp_s - scans.front().timestamp_s) /
                          static_cast<double>(scans.size() - 1);
  const double recorded_period = interval * static_cast<double>(scans.size());
  const double speed = 20.0 * interval;  // 20 frames/s
  DaemonConfig config = pinned_config(options);
  config.frame_budget_ms = 0.0;
  ReplaySourceConfig replay;
  replay.path = dir;
  replay.options.speed = speed;
  replay.options.loop = true;
  config.sources.push_back({"bench live", replay, std::nullopt});
  std::vector<std::vector<double>> lap_ms;
  run_daemon(config, options.seconds, {}, [&](std::shared_ptr<const Frame> frame) {
    const double laps_in =
        (frame->newest_scan_time_s - scans.front().timestamp_s + 0.5 * interval) / recorded_period;
    const auto lap = static_cast<std::size_t>(std::floor(laps_in));
    if (lap_ms.size() <= lap) lap_ms.resize(lap + 1);
    // A lap's last quarter: the frames of (nearly) the whole sweep, alike from lap to lap.
    if (laps_in - std::floor(laps_in) >= 0.75) lap_ms[lap].push_back(frame->render_ms);
  });
  std::error_code ec;
  std::filesystem::remove_all(dir, ec);
  LapReport report;
  report.name = fmt::format("{}-frame sweep looped, no budget", scans.size());
  report.period_s = recorded_period / speed;
  if (!lap_ms.empty()) lap_ms.pop_back();  // the lap the run ended in
  for (const auto& ms : lap_ms) {
    report.median_ms.push_back(percentile(ms, 0.5));
    report.frames.push_back(ms.size());
  }
  return report;
}

nlohmann::json report_json(const CaseReport& r) {
  nlohmann::json levels = nlohmann::json::object();
  for (const auto& [level, n] : r.levels) levels[std::to_string(level)] = n;
  nlohmann::json ladder = nlohmann::json::array();
  for (const auto& rung : r.ladder) {
    ladder.push_back({{"level", rung.level},
                      {"ms", rung.ms},
                      {"psnr_db", std::isfinite(rung.psnr_db) ? nlohmann::json(rung.psnr_db)
                                                              : nlohmann::json(nullptr)}});
  }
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
          {"full_quality_ms", r.full_quality_ms},
          {"ladder", ladder}};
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
  if (r.ladder.empty()) return;
  fmt::print("  {:<34} the ladder on the last sampled frame's scans (median of 3 renders):\n", "");
  for (const auto& rung : r.ladder) {
    const render::QualityLevel& q = render::quality_ladder()[rung.level];
    fmt::print(
        "  {:<34} level {:>2}: planes {:>4} scale {:<5g} divisor ×{} per step {}  {:>7.1f} ms  "
        "{}\n",
        "", rung.level, q.max_planes == 0 ? std::string("all") : std::to_string(q.max_planes),
        q.render_scale, q.shadow_divisor_factor, q.planes_per_step, rung.ms,
        std::isfinite(rung.psnr_db) ? fmt::format("{:.1f} dB", rung.psnr_db)
                                    : std::string("exact"));
  }
}

void print_laps(const LapReport& r) {
  std::string laps;
  std::vector<double> later;  // the laps after the first, which starts from an empty renderer
  for (std::size_t i = 0; i < r.median_ms.size(); ++i) {
    laps += r.frames[i] == 0 ? std::string(" –") : fmt::format(" {:.0f}", r.median_ms[i]);
    if (i > 0 && r.frames[i] > 0) later.push_back(r.median_ms[i]);
  }
  fmt::print(
      "  {:<34} laps of {:.1f} s at 20 frames/s; median frame ms in each lap's last quarter:{}\n",
      r.name, r.period_s, laps);
  if (later.empty()) return;
  double mean = 0.0;
  for (double ms : later) mean += ms / static_cast<double>(later.size());
  const auto [lo, hi] = std::minmax_element(later.begin(), later.end());
  fmt::print("  {:<34} the laps after the first within {:+.0f} % … {:+.0f} % of their mean\n", "",
             100.0 * (*lo / mean - 1.0), 100.0 * (*hi / mean - 1.0));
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
          [t0](double ts) { return ts - t0; }, live.rate_hz(), options.ladder));
    }
    // 2. The same survey written to disk and replayed at twice its pace.
    {
      io::SyntheticOptions survey_options;
      survey_options.kind = io::SyntheticKind::Sonar;
      survey_options.pings = 600;
      survey_options.seed = 1;
      survey_options.track = io::SyntheticTrack::Loop;
      survey_options.stabilised = true;
      const std::filesystem::path dir = write_survey(survey_options);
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
          [t0, speed](double ts) { return (ts - t0) / speed; }, own_rate * speed, false));
      std::error_code ec;
      std::filesystem::remove_all(dir, ec);
    }

    // 3. A short sweep looped: each lap must cost what the last did.
    const LapReport laps = run_lap_case(options);

    fmt::print(
        "echoslice bench live — echosliced's pipeline in process, {}×{} shaded, store of 256, "
        "render.tiles {}, daemon.max_frame_rate_hz 10, daemon.frame_budget_ms {}\n",
        options.width, options.height, options.tiles,
        options.budget_ms ? fmt::format("{:g}", *options.budget_ms) : std::string("auto (100)"));
    fmt::print("  {:<34} {:>6} {:>8} {:>8} {:>9}\n", "case", "fps", "p50 ms", "p99 ms", "own");
    nlohmann::json all = nlohmann::json::array();
    for (const CaseReport& r : reports) {
      print_report(r);
      all.push_back(report_json(r));
    }
    print_laps(laps);
    if (options.json) {
      std::ofstream out(*options.json);
      out << nlohmann::json{{"cases", all},
                            {"laps",
                             {{"case", laps.name},
                              {"period_s", laps.period_s},
                              {"median_ms", laps.median_ms},
                              {"frames", laps.frames}}}}
                 .dump(2)
          << "\n";
      if (!out) throw std::runtime_error("cannot write " + options.json->string());
    }
    return 0;
  } catch (const std::exception& error) {
    fmt::print(stderr, "echoslice bench live: {}\n", error.what());
    return 1;
  }
}

}  // namespace echoslice::cli
