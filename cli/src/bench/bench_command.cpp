// `echoslice bench`: the benchmarks' options. Each benchmark reports ratios measured side by
// side in one run (these machines are noisy); its work is in its own file.

#include <memory>
#include <string>

#include <CLI/CLI.hpp>

#include "bench/filter_bench.hpp"
#include "bench/ingest_bench.hpp"
#include "bench/live_bench.hpp"
#include "bench/render_bench.hpp"
#include "bench/schools_bench.hpp"
#include "bench/stream_bench.hpp"
#include "command.hpp"
#include "shared_flags.hpp"

namespace echoslice::cli {

namespace {

// --json FILE, kept apart from the options' optional path so that CLI11 sees a string.
template <class Options>
struct WithJson {
  Options options;
  std::string json;
  int run(int (*bench)(const Options&)) {
    if (!json.empty()) options.json = json;
    return bench(options);
  }
};

void add_render_bench(CLI::App& bench, Commands& commands) {
  auto state = std::make_shared<WithJson<BenchRenderOptions>>();
  BenchRenderOptions& options = state->options;
  auto* command = bench.add_subcommand(
      "render",
      "The reference workload of Paper D, Table 1: 128 scans of 434×343, 518 and 259 planes, "
      "768×407, skipping 1 and 6; median frame time beside its floor (the same planes as "
      "one-tap textured quads over the same screen area)");
  command->add_option("--repeats", options.repeats, "Frames per case (median)")
      ->check(CLI::Range(1u, 1000u))
      ->capture_default_str();
  command->add_option("--scans", options.scans, "Scans in the store")
      ->check(CLI::Range(2u, 4096u))
      ->capture_default_str();
  command->add_option("--json", state->json, "Write the JSON report to this file");
  command->add_flag("--stabilised", options.stabilised,
                    "Synthesise the scans with roll- and pitch-stabilised beams");
  command->add_option("--skip-tolerance", options.skip_tolerance_m,
                      "Add rows with error-bounded skipping at this tolerance (m)");
  command->add_flag("--shadow-error", options.shadow_error,
                    "Also measure the reduced occlusion buffer's error against the "
                    "full-resolution buffer updated at every plane (slow: ~1 min)");
  command->add_option("--tiles", options.tile_grid, "Tiles per scan side")
      ->check(CLI::Range(1u, 64u))
      ->capture_default_str();
  commands.push_back({command, [state] { return state->run(run_bench_render); }});
}

void add_ingest_bench(CLI::App& bench, Commands& commands) {
  auto options = std::make_shared<BenchIngestOptions>();
  auto* command = bench.add_subcommand(
      "ingest",
      "Scans/s accepted over loopback TCP (434×343 u8) by echosliced's pipeline in process "
      "while its render thread stores and renders them; the loss must be zero");
  command->add_option("--scans", options->scans, "Scans to send")
      ->check(CLI::Range(1u, 1000000u))
      ->capture_default_str();
  command->add_option("--queue", options->queue, "Scans the queue holds (ingest.queue_capacity)")
      ->check(CLI::Range(1u, 65536u))
      ->capture_default_str();
  command
      ->add_option("--frame-rate", options->max_frame_rate_hz,
                   "Frames a second at most (daemon.max_frame_rate_hz)")
      ->check(CLI::Range(0.1, 1000.0))
      ->capture_default_str();
  commands.push_back({command, [options] { return run_bench_ingest(*options); }});
}

void add_stream_bench(CLI::App& bench, Commands& commands) {
  auto state = std::make_shared<WithJson<BenchStreamOptions>>();
  BenchStreamOptions& options = state->options;
  auto* command = bench.add_subcommand(
      "stream",
      "Frames out: JPEG and PNG encode time, frames/s delivered to 1 and to 16 clients over "
      "loopback (MJPEG, the raw frame stream in JPEG and RGBA8), and scan-to-frame latency "
      "p50/p99 through an in-process echosliced against p99 <= one frame period + one encode");
  command->add_option("--width", options.width, "Frame width")
      ->check(CLI::Range(16u, 8192u))
      ->capture_default_str();
  command->add_option("--height", options.height, "Frame height")
      ->check(CLI::Range(16u, 8192u))
      ->capture_default_str();
  command->add_option("--planes", options.planes, "Planes of the latency phase's frames")
      ->check(CLI::Range(1u, 8192u))
      ->capture_default_str();
  command->add_option("--clients", options.many_clients, "Clients of the many-client cases")
      ->check(CLI::Range(1u, 1000u))
      ->capture_default_str();
  command->add_option("--delivery-s", options.delivery_s, "Seconds per delivery case")
      ->check(CLI::Range(0.5, 600.0))
      ->capture_default_str();
  command
      ->add_option("--offered-hz", options.offered_hz,
                   "Frames published per second in the delivery cases")
      ->check(CLI::Range(1.0, 100000.0))
      ->capture_default_str();
  command->add_option("--latency-s", options.latency_s, "Seconds of scans in the latency phase")
      ->check(CLI::Range(1.0, 3600.0))
      ->capture_default_str();
  command->add_option("--scan-rate", options.scan_rate_hz, "Scans per second in the latency phase")
      ->check(CLI::Range(0.1, 1000.0))
      ->capture_default_str();
  command
      ->add_option("--frame-rate", options.max_frame_rate_hz,
                   "daemon.max_frame_rate_hz in the latency phase")
      ->check(CLI::Range(0.1, 1000.0))
      ->capture_default_str();
  command->add_option("--json", state->json, "Write the JSON report to this file");
  commands.push_back({command, [state] { return state->run(run_bench_stream); }});
}

void add_filter_bench(CLI::App& bench, Commands& commands) {
  auto state = std::make_shared<WithJson<BenchFilterOptions>>();
  BenchFilterOptions& options = state->options;
  auto* command = bench.add_subcommand(
      "filter",
      "Lowest-variance streamline filtering of 434×343 synthetic ultrasound scans: scans/s of "
      "the fast and the plain per-pixel implementation side by side, the speed-up, and edge "
      "displacement and noise reduction beside 3×3 median, 3×3 mean and bilateral filters");
  command->add_option("--scans", options.scans, "Scans for the fast timing")
      ->check(CLI::Range(1u, 65536u))
      ->capture_default_str();
  command->add_option("--plain-scans", options.plain_scans, "Scans for the plain timing")
      ->check(CLI::Range(1u, 1000u))
      ->capture_default_str();
  add_filter_params(*command, options.params);
  command->add_option("--json", state->json, "Write the JSON report to this file");
  commands.push_back({command, [state] { return state->run(run_bench_filter); }});
}

void add_schools_bench(CLI::App& bench, Commands& commands) {
  auto state = std::make_shared<WithJson<BenchSchoolsOptions>>();
  BenchSchoolsOptions& options = state->options;
  auto* command = bench.add_subcommand(
      "schools",
      "What the sea bottom and school detection cost a ping of 434×343 synthetic sonar, beside "
      "storing it alone (interleaved, the same pings), against 20 pings/s");
  command->add_option("--pings", options.pings, "Pings")
      ->check(CLI::Range(8u, 100000u))
      ->capture_default_str();
  command->add_option("--json", state->json, "Write the JSON report to this file");
  commands.push_back({command, [state] { return state->run(run_bench_schools); }});
}

void add_live_bench(CLI::App& bench, Commands& commands) {
  auto state = std::make_shared<WithJson<BenchLiveOptions>>();
  BenchLiveOptions& options = state->options;
  auto* command = bench.add_subcommand(
      "live",
      "echosliced's pipeline with its frame-time budget on the default synthetic survey at 10 "
      "pings/s and on its replay at 20 pings/s: frames/s, scan-to-frame p50/p99, scans in a "
      "frame of their own, quality levels, PSNR of budgeted frames against full quality; a "
      "looped sweep's frame times lap by lap");
  command->add_option("--seconds", options.seconds, "Seconds per case")
      ->check(CLI::Range(5.0, 3600.0))
      ->capture_default_str();
  command->add_option("--width", options.width, "Frame width")
      ->check(CLI::Range(16u, 4096u))
      ->capture_default_str();
  command->add_option("--height", options.height, "Frame height")
      ->check(CLI::Range(16u, 4096u))
      ->capture_default_str();
  command
      ->add_option("--psnr-frames", options.psnr_frames,
                   "Budgeted frames per case rendered again at full quality")
      ->check(CLI::Range(0u, 100u))
      ->capture_default_str();
  command
      ->add_option("--budget-ms", options.budget_ms,
                   "daemon.frame_budget_ms (default: auto, one frame period)")
      ->check(CLI::Range(0.0, 60000.0));
  command->add_option("--tiles", options.tiles, "render.tiles: each scan cut into N × N tiles")
      ->check(CLI::Range(1u, 64u))
      ->capture_default_str();
  command->add_flag("--ladder", options.ladder,
                    "Also render the live case's last sampled scans at every quality level: "
                    "time and PSNR against level 0");
  command->add_option("--json", state->json, "Write the JSON report to this file");
  commands.push_back({command, [state] { return state->run(run_bench_live); }});
}

}  // namespace

void add_bench_commands(CLI::App& app, Commands& commands) {
  auto* bench = app.add_subcommand("bench", "Benchmarks (ratios measured side by side in one run)");
  bench->require_subcommand(1);
  // The order of `echoslice bench --help`.
  add_render_bench(*bench, commands);
  add_ingest_bench(*bench, commands);
  add_stream_bench(*bench, commands);
  add_filter_bench(*bench, commands);
  add_schools_bench(*bench, commands);
  add_live_bench(*bench, commands);
}

}  // namespace echoslice::cli
