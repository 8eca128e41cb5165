#pragma once
// `echoslice bench ingest`: scans/s accepted over loopback TCP (434 × 343 u8 frames) by
// echosliced's own pipeline in process (TCP source, queue, render thread taking them into the
// store and rendering), with the loss (sent − stored).

#include <cstdint>

namespace echoslice::cli {

struct BenchIngestOptions {
  std::uint32_t scans = 4000;
  std::uint32_t width = 434;
  std::uint32_t height = 343;
  std::uint32_t queue = 256;        // ingest.queue_capacity
  double max_frame_rate_hz = 10.0;  // daemon.max_frame_rate_hz
};
int run_bench_ingest(const BenchIngestOptions& options);

}  // namespace echoslice::cli
