#pragma once
// Where the viewer's frames come from and its commands go: the pipeline in this process
// (local_backend.hpp) or a daemon over the network (remote mode). The window thread only
// asks; nothing here blocks it.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "echoslice/daemon/pipeline/latest_frame.hpp"

namespace echoslice::viewer {

class ViewerBackend {
 public:
  virtual ~ViewerBackend() = default;
  virtual std::string description() const = 0;
  // The newest frame if numbered above `after`; null otherwise. Never waits.
  virtual std::shared_ptr<const daemon::Frame> newer_frame(std::uint64_t after) = 0;
  // A control command (docs/protocol.md, "Control"); a refusal comes back in take_messages.
  virtual void send(const std::string& command) = 0;
  // The settings version of the last accepted command (frames at or above it show it).
  virtual std::uint64_t accepted_version() const = 0;
  // Refusals and connection problems since the last call, for the status line.
  virtual std::vector<std::string> take_messages() = 0;
  // The daemon's status as /status gives it (JSON text); "{}" before the first.
  virtual std::string status_json() = 0;
};

}  // namespace echoslice::viewer
