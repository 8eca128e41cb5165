#pragma once
// Remote mode: a daemon's frames over its WebSocket (/ws) and its status over GET /status,
// on a thread of their own; commands go out over the same WebSocket. A lost connection is
// retried every two seconds and said in take_messages; the window keeps showing the last
// frame meanwhile.

#include <cstdint>
#include <memory>
#include <string>

#include "echoslice/viewer/viewer_backend.hpp"

namespace echoslice::viewer {

struct RemoteAddress {
  std::string host;  // a name or an IP address
  std::uint16_t port = 8080;
};

// "http://HOST:PORT/", "ws://HOST:PORT", "HOST:PORT" or "HOST" (port 8080); throws
// std::invalid_argument saying what is accepted.
RemoteAddress parse_remote_address(const std::string& text);

class RemoteBackend : public ViewerBackend {
 public:
  // `token`: http.control_token of the daemon, if it has one (commands need it).
  RemoteBackend(RemoteAddress address, std::string token);
  ~RemoteBackend() override;

  std::string description() const override;
  std::shared_ptr<const daemon::Frame> newer_frame(std::uint64_t after) override;
  void send(const std::string& command) override;
  // While a command awaits its reply: the largest version, so that waits for it hold.
  std::uint64_t accepted_version() const override;
  std::vector<std::string> take_messages() override;
  std::string status_json() override;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace echoslice::viewer
