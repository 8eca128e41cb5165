#pragma once
// The frames as H.264 video through GStreamer (docs/protocol.md, "Video"): a pump thread takes
// the newest frame at a constant rate (the last one again where the renderer is slower) into
// one encoder (x264, zero-latency tuning, constant bit rate); each encoded picture gets its
// frame's metadata record as an SEI message (h264_sei.hpp, video_metadata.hpp) and goes to
// the RTSP server's shared stream (rtsp://HOST:PORT/live) and to the HLS writer (hlssink2).
// It reads the latest-frame slot like every other consumer: a slow encoder skips frames and
// never holds up the render thread.

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>

#include "echoslice/daemon/config/daemon_config.hpp"
#include "echoslice/daemon/pipeline/daemon_status.hpp"
#include "echoslice/daemon/pipeline/latest_frame.hpp"

namespace echoslice::daemon {

class VideoStreamer {
 public:
  // Starts the encoder and the outputs `config` turns on, `rate_hz` pictures a second. Throws
  // std::runtime_error naming what failed (a missing GStreamer element and its package, an
  // address in use, an HLS folder that cannot be made): start-up errors.
  VideoStreamer(const VideoConfig& config, LatestFrame& frames, double rate_hz);
  ~VideoStreamer();  // stops
  VideoStreamer(const VideoStreamer&) = delete;
  VideoStreamer& operator=(const VideoStreamer&) = delete;

  // Ends the pump, the encoder and the servers; RTSP clients are disconnected.
  void stop();
  VideoStatus status() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace echoslice::daemon
