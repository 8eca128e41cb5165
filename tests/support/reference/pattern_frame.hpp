#pragma once
// Frames of known pixels for the frame servers' tests (published into a LatestFrame by the
// test, no renderer): a smooth pattern that differs from frame to frame — red across, green
// down, blue by number — so that a decoded frame can be compared with what was published.

#include <cstdint>
#include <memory>

#include "echoslice/daemon/pipeline/latest_frame.hpp"

namespace echoslice::testing {

struct PatternOptions {
  std::uint32_t width = 40;
  std::uint32_t height = 24;
  bool alpha_by_number = false;  // 255 − number (RGBA8 must carry it; JPEG drops it); else 255
  double oldest_scan_time_s = 10.0;  // the newest is this + number
};

inline std::shared_ptr<const daemon::Frame> pattern_frame(std::uint64_t number,
                                                          const PatternOptions& options = {}) {
  auto frame = std::make_shared<daemon::Frame>();
  frame->number = number;
  frame->image.width = options.width;
  frame->image.height = options.height;
  frame->image.pixels.resize(std::size_t{4} * options.width * options.height);
  for (std::uint32_t y = 0; y < options.height; ++y) {
    for (std::uint32_t x = 0; x < options.width; ++x) {
      std::uint8_t* p = frame->image.at(x, y);
      p[0] = static_cast<std::uint8_t>(x * 255 / (options.width - 1));
      p[1] = static_cast<std::uint8_t>(y * 255 / (options.height - 1));
      p[2] = static_cast<std::uint8_t>((number * 40) % 256);
      p[3] = options.alpha_by_number ? static_cast<std::uint8_t>(255 - number) : 255;
    }
  }
  frame->oldest_scan_time_s = options.oldest_scan_time_s;
  frame->newest_scan_time_s = options.oldest_scan_time_s + static_cast<double>(number);
  frame->scans = static_cast<std::uint32_t>(number) + 2;
  return frame;
}

// Noise, so that a frame (12 MB as RGBA8, 2048 × 1536) is more than the socket buffers on the
// way hold and JPEG cannot shrink it much: a client that does not read blocks its writer.
inline std::shared_ptr<const daemon::Frame> noise_frame(std::uint64_t number) {
  auto frame = std::make_shared<daemon::Frame>();
  frame->number = number;
  frame->image.width = 2048;
  frame->image.height = 1536;
  frame->image.pixels.resize(std::size_t{4} * 2048 * 1536);
  std::uint32_t state = static_cast<std::uint32_t>(number) * 2654435761u + 1u;
  for (std::uint8_t& byte : frame->image.pixels) {
    state = state * 1664525u + 1013904223u;
    byte = static_cast<std::uint8_t>(state >> 24);
  }
  return frame;
}

}  // namespace echoslice::testing
