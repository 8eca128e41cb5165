#pragma once
// Local mode: the daemon's pipeline in this process (sources → store → a render thread with
// its own headless context), without its HTTP side or files; the viewer shows its frames.

#include <chrono>
#include <memory>
#include <mutex>

#include "echoslice/daemon/config/daemon_config.hpp"
#include "echoslice/daemon/pipeline/live_daemon.hpp"
#include "echoslice/viewer/viewer_backend.hpp"

namespace echoslice::viewer {

class LocalBackend : public ViewerBackend {
 public:
  // Throws std::runtime_error for start-up failures (as the daemon does).
  explicit LocalBackend(daemon::DaemonConfig config);

  std::string description() const override;
  std::shared_ptr<const daemon::Frame> newer_frame(std::uint64_t after) override;
  void send(const std::string& command) override;
  std::uint64_t accepted_version() const override;
  std::vector<std::string> take_messages() override;
  std::string status_json() override;

 private:
  std::unique_ptr<daemon::LiveDaemon> daemon_;
  std::vector<std::string> messages_;
  std::string status_ = "{}";
  std::chrono::steady_clock::time_point status_at_{};
};

}  // namespace echoslice::viewer
