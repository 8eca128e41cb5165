#pragma once
// The raw TCP frame stream for native clients (docs/protocol.md, "Raw frame stream"): a hello
// on connect, then per frame a fixed little-endian header and the JPEG or RGBA8 payload. Its
// own IO thread, one strand per client; each frame is encoded once per format for every
// client (EncodedFrames), and each client is sent the newest frame once it has taken the
// previous one, so a slow client skips frames and never holds the renderer or the others.

#include <cstdint>
#include <memory>

#include "echoslice/daemon/config/daemon_config.hpp"
#include "echoslice/daemon/pipeline/daemon_status.hpp"
#include "echoslice/daemon/pipeline/latest_frame.hpp"

namespace echoslice::daemon {

class FrameStreamServer {
 public:
  // Throws std::runtime_error naming output.frame_stream when it cannot listen.
  FrameStreamServer(const FrameStreamConfig& config, LatestFrame& frames);
  ~FrameStreamServer();  // stops
  FrameStreamServer(const FrameStreamServer&) = delete;
  FrameStreamServer& operator=(const FrameStreamServer&) = delete;

  // Closes the listener and every connection and joins the thread; idempotent.
  void stop();

  std::uint16_t port() const;  // the one bound (port 0: any free one)
  FrameStreamStatus status() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace echoslice::daemon
