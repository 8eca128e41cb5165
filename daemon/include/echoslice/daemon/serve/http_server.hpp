#pragma once
// The daemon's HTTP/1.1 server (Boost.Beast): /health, /status, /metrics, /frame.jpg,
// /frame.png, /stream.mjpg, POST /control and the WebSocket /ws (docs/protocol.md, "HTTP").
// Its own IO threads, one strand per connection; frames are encoded once each on the
// encoders' worker threads and shared by every client; a slow client skips frames and never
// holds the renderer or the others.

#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "echoslice/daemon/config/daemon_config.hpp"
#include "echoslice/daemon/control/controls.hpp"
#include "echoslice/daemon/pipeline/daemon_status.hpp"
#include "echoslice/daemon/pipeline/latest_frame.hpp"

namespace echoslice::daemon {

class HttpServer {
 public:
  // Control commands (JSON text) → the reply; a refusal the server decides (unauthorised,
  // over the rate) goes through `refuse` so that it is counted with the others.
  using ControlHandler = std::function<ControlReply(std::string_view command)>;
  using RefusalHandler = std::function<ControlReply(unsigned http_status, const std::string& why)>;

  // `status` gives the daemon's counters for /status and /metrics (called on the server's
  // threads; the server adds its own); `control` takes commands (none: /control and /ws
  // commands are answered 404). Throws std::runtime_error when it cannot listen.
  HttpServer(const HttpConfig& config, LatestFrame& frames, std::function<DaemonStatus()> status,
             ControlHandler control = {}, RefusalHandler refuse = {});
  ~HttpServer();  // stops
  HttpServer(const HttpServer&) = delete;
  HttpServer& operator=(const HttpServer&) = delete;

  // Closes the listener and every connection and joins the threads; idempotent.
  void stop();

  std::uint16_t port() const;  // the one bound (http.listen's port 0: any free one)
  std::string url() const;     // "http://ADDRESS:PORT/"
  HttpStatus status() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace echoslice::daemon
