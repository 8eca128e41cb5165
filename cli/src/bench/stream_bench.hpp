#pragma once
// `echoslice bench stream`: the frame fan-out in one run, at the daemon's render size —
// JPEG and PNG encode time per frame, frames/s delivered to 1 and to many clients over
// loopback (MJPEG over HTTP, the raw frame stream in JPEG and RGBA8), and scan-to-frame
// latency through an in-process echosliced (a scan's send time to the first delivered frame
// that shows it) against its goal: p99 ≤ one frame period + one encode; and the render
// thread's time per frame with the synchronous readback beside the pixel-buffer-object one.

#include <cstdint>
#include <filesystem>
#include <optional>

namespace echoslice::cli {

struct BenchStreamOptions {
  std::uint32_t width = 768;  // the daemon's default render size
  std::uint32_t height = 407;
  std::uint32_t planes = 128;  // the latency phase's frames (the daemon default: ~1 s each)
  std::uint32_t repeats = 50;  // encodes per format; the median is reported
  double delivery_s = 3.0;     // per delivery case
  double offered_hz = 500.0;   // frames published per second in the delivery cases
  std::uint32_t many_clients = 16;
  double latency_s = 10.0;  // scans sent in the latency phase, for this long
  double scan_rate_hz = 10.0;
  double max_frame_rate_hz = 10.0;     // daemon.max_frame_rate_hz in the latency phase
  std::uint32_t readback_frames = 15;  // per readback case (sync, async), alternating
  std::optional<std::filesystem::path> json;
};

int run_bench_stream(const BenchStreamOptions& options);

}  // namespace echoslice::cli
