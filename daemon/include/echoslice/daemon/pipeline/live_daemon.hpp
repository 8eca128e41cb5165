#pragma once
// The live pipeline of `echosliced`: sources (IO threads) → validation → one bounded queue →
// the render thread (store, frames) → the latest-frame slot → consumers (the frame file, the
// HTTP server).
// When the renderer lags it takes every queued scan at once into the store and renders one
// frame for them: frames are skipped, scans never. Only the render thread touches GL.

#include <array>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "echoslice/daemon/config/daemon_config.hpp"
#include "echoslice/daemon/control/controls.hpp"
#include "echoslice/daemon/pipeline/daemon_status.hpp"
#include "echoslice/daemon/pipeline/latest_frame.hpp"

namespace echoslice::daemon {

class FrameStreamServer;
class HttpServer;
class VideoStreamer;

class LiveDaemon {
 public:
  // Starts the sources and the render thread. Throws std::runtime_error for start-up
  // failures (no GL context, a port taken) with what and where. The servers are not its own:
  // its owner builds them around it (start_servers, servers.hpp) and hands them over.
  explicit LiveDaemon(DaemonConfig config);
  ~LiveDaemon();  // stops
  LiveDaemon(const LiveDaemon&) = delete;
  LiveDaemon& operator=(const LiveDaemon&) = delete;

  // Runs until `should_stop` says so (polled every 100 ms), `daemon.run_for_s` passes, or
  // the render thread fails; logs status lines. 0: a clean stop; 1: the render thread failed.
  int run(const std::function<bool()>& should_stop);
  // The servers that read the frames and the status, built around this daemon: stop() stops
  // them first, the status shows them. A null one leaves the one handed over before.
  void serve(std::unique_ptr<FrameStreamServer> frame_stream, std::unique_ptr<HttpServer> http);
  void serve_video(std::unique_ptr<VideoStreamer> video);

  // Stops the servers, the sources, then the render thread, then the consumers; idempotent.
  void stop();

  // The configuration read again (SIGHUP, `origin` names the file): its render settings and
  // store capacity replace those in force, commanded changes included, from the next frame;
  // the rest keeps its running values until a restart. Returns the restart-only sections in
  // which `next` differs from the configuration running (also logged).
  std::vector<std::string> reload(const DaemonConfig& next, const std::string& origin);
  // A reload whose file could not be used: the configuration in force stays; logged, counted.
  void reload_failed(const std::string& why);

  // The counters now, with the rates of the last status interval; unlike status(), it
  // leaves the rates' interval alone (for the HTTP /status and /metrics).
  DaemonStatus snapshot() const;
  // The counters now; the rates cover the time since the previous call.
  DaemonStatus status();
  LatestFrame& frames();
  Controls& controls();
  const DaemonConfig& config() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace echoslice::daemon
