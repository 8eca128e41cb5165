#pragma once
// `echoslice bench filter`: throughput of the lowest-variance streamline filter on synthetic
// ultrasound scans (fast and plain implementations side by side in one run), and the
// evidence table: edge displacement and noise reduction beside 3 × 3 median, 3 × 3 mean and
// bilateral filters on a speckle phantom with known boundaries.

#include <cstdint>
#include <filesystem>
#include <optional>

#include "echoslice/filter/streamline_filter.hpp"

namespace echoslice::cli {

struct BenchFilterOptions {
  std::uint32_t scans = 64;       // fast implementation: this many scans, after one warm-up
  std::uint32_t plain_scans = 2;  // the plain one is ~100× slower
  std::uint32_t width = 434;      // Paper D, Table 1's scans
  std::uint32_t height = 343;
  filter::StreamlineFilterParams params;  // threads 0: all cores
  std::optional<std::filesystem::path> json;
};

int run_bench_filter(const BenchFilterOptions& options);

}  // namespace echoslice::cli
