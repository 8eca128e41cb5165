#include "echoslice/viewer/local_backend.hpp"

#include <nlohmann/json.hpp>

namespace echoslice::viewer {

namespace {

daemon::DaemonConfig without_outputs(daemon::DaemonConfig config) {
  config.http.enabled = false;  // the window is the output
  config.frame_file.clear();
  config.status_file.clear();
  config.status_interval_s = 0.0;
  return config;
}

}  // namespace

LocalBackend::LocalBackend(daemon::DaemonConfig config)
    : daemon_(std::make_unique<daemon::LiveDaemon>(without_outputs(std::move(config)))) {}

std::string LocalBackend::description() const {
  const auto status = daemon_->snapshot();
  std::string sources;
  for (const auto& source : status.sources)
    sources += (sources.empty() ? "" : ", ") + source.description;
  return "local: " + sources;
}

std::shared_ptr<const daemon::Frame> LocalBackend::newer_frame(std::uint64_t after) {
  auto frame = daemon_->frames().latest();
  return frame && frame->number > after ? frame : nullptr;
}

void LocalBackend::send(const std::string& command) {
  const auto latest = daemon_->frames().latest();
  const daemon::ControlReply reply =
      daemon_->controls().apply(command, latest ? std::optional(latest->camera) : std::nullopt);
  if (reply.http_status != 200) {
    messages_.push_back(
        nlohmann::json::parse(reply.body, nullptr, false).value("error", reply.body));
  }
}

std::uint64_t LocalBackend::accepted_version() const { return daemon_->controls().version(); }

std::vector<std::string> LocalBackend::take_messages() { return std::exchange(messages_, {}); }

std::string LocalBackend::status_json() {
  // The rates cover the time since the previous call: a second keeps them steady.
  const auto now = std::chrono::steady_clock::now();
  if (now - status_at_ >= std::chrono::seconds(1)) {
    status_ = daemon::status_json(daemon_->status());
    status_at_ = now;
  }
  return status_;
}

}  // namespace echoslice::viewer
