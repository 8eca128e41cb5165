#pragma once
// `echoslice bench schools`: what finding the sea bottom and the fish schools costs each ping
// of 434×343 synthetic sonar, measured side by side with storing the ping alone (the same
// pings, interleaved), against the 50 ms a ping at 20 pings/s leaves.

#include <cstdint>
#include <filesystem>
#include <optional>

namespace echoslice::cli {

struct BenchSchoolsOptions {
  std::uint32_t pings = 200;
  std::uint32_t width = 434;  // Paper D, Table 1's scans
  std::uint32_t height = 343;
  std::optional<std::filesystem::path> json;
};

int run_bench_schools(const BenchSchoolsOptions& options);

}  // namespace echoslice::cli
