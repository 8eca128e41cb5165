#pragma once
// The frames' way out of the render thread: a slot that holds only the newest frame. The
// render thread publishes and never waits; each consumer (the frame file, later every
// streaming client) takes the newest frame when it is ready for one, so a slow consumer
// skips frames and never delays the renderer or the others.

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>

#include "echoslice/io/core/rgba_image.hpp"
#include "echoslice/render/core/camera.hpp"
#include "echoslice/render/core/frame_quality.hpp"
#include "echoslice/render/core/render_settings.hpp"

namespace echoslice::daemon {

struct Frame {
  std::uint64_t number = 0;  // 1, 2, … in rendering order
  io::RgbaImage image;
  double oldest_scan_time_s = 0.0;  // the scan time range the frame shows
  double newest_scan_time_s = 0.0;
  std::uint32_t scans = 0;  // live scans in the store
  std::chrono::steady_clock::time_point rendered_at;
  double render_ms = 0.0;
  render::Camera camera;  // the one it was rendered with (the default framing, or the set one)
  std::uint64_t settings_version = 0;  // the control commands applied (controls.hpp)
  // Fish schools (school_json.hpp), JSON arrays: the open ones as the frame was rendered, and
  // what happened to schools since the previous frame ({"event", "school"} objects).
  std::string schools_json = "[]";
  std::string school_events_json = "[]";
  // What the frame-time budget rendered it at (frame_quality.hpp), and the settings it
  // degraded: those of the frame's configured image, camera and data defaults included
  // (`echoslice bench live` renders them again for the PSNR of budgeted frames).
  render::FrameQuality quality;
  render::RenderSettings settings;
};

class LatestFrame {
 public:
  void publish(std::shared_ptr<const Frame> frame);
  // The newest frame if its number is above `after`, waiting up to `timeout` for one; null
  // when none came or the slot is closed.
  std::shared_ptr<const Frame> wait_newer(std::uint64_t after, std::chrono::milliseconds timeout);
  std::shared_ptr<const Frame> latest() const;
  // Wakes every waiter for good (shutting down).
  void close();

 private:
  mutable std::mutex mutex_;
  std::condition_variable published_;
  std::shared_ptr<const Frame> frame_;
  bool closed_ = false;
};

}  // namespace echoslice::daemon
