#pragma once
// `echoslice bench render`: the reference workload of Paper D, Table 1, timed side by side
// with its floor in one run (these machines are noisy: ratios, not absolute times, compare).

#include <cstdint>
#include <filesystem>
#include <optional>

namespace echoslice::cli {

struct BenchRenderOptions {
  std::uint32_t scans = 128;  // Table 1: 128 scans of 434 × 343
  std::uint32_t width = 434;
  std::uint32_t height = 343;
  std::uint32_t viewport_width = 768;  // Paper A's viewport
  std::uint32_t viewport_height = 407;
  std::uint32_t tile_grid = 1;             // tiles per scan side for transfer-function culling
  std::optional<double> skip_tolerance_m;  // adds rows with error-bounded skipping
  bool stabilised = false;                 // synthetic sonar with roll- and pitch-stabilised beams
  bool shadow_error = false;               // adds the occlusion buffer's error table (slow)
  std::uint32_t repeats = 7;  // frames per case, after one warm-up; the median is reported
  std::optional<std::filesystem::path> json;  // also write the report here
};

int run_bench_render(const BenchRenderOptions& options);

}  // namespace echoslice::cli
