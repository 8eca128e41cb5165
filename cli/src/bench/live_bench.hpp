#pragma once
// `echoslice bench live`: echosliced's own pipeline in process with its frame-time budget —
// the default synthetic survey live at 10 pings/s, and the same survey written to disk and
// replayed at 20 pings/s — at the default size and shading: frames/s, scan-to-frame latency,
// the share of scans shown in a frame of their own, the quality levels used, and the PSNR of
// budgeted frames against the full-quality frame of the same scans (rendered again after the
// run from the frame's own settings); and a short sweep replayed in a loop with the budget
// off, whose frame times must not grow from lap to lap.

#include <cstdint>
#include <filesystem>
#include <optional>

namespace echoslice::cli {

struct BenchLiveOptions {
  double seconds = 40.0;  // per case; the store of 256 fills after 25.6 s at 10 pings/s
  std::uint32_t width = 768;
  std::uint32_t height = 407;
  std::uint32_t psnr_frames = 6;    // budgeted frames of each case rendered again at full quality
  std::optional<double> budget_ms;  // daemon.frame_budget_ms; none: "auto"
  // Every level of the ladder rendered from the first case's last sampled frame: its time and
  // its PSNR against level 0 (what the ladder's order is chosen from).
  bool ladder = false;
  std::uint32_t tiles = 8;  // render.tiles (the default configuration's)
  std::optional<std::filesystem::path> json;
};

int run_bench_live(const BenchLiveOptions& options);

}  // namespace echoslice::cli
