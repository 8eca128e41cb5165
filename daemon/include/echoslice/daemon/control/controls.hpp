#pragma once
// The control API (docs/protocol.md, "Control"): one JSON command set for POST /control and
// the WebSocket. A command is parsed and validated on the caller's thread against the
// settings in force, all of it or none; the render thread takes the new settings between
// frames (newer_than) and renders the next frame with them even when no scan arrived.

#include <array>
#include <atomic>
#include <cstdint>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>

#include "echoslice/daemon/config/render_options.hpp"
#include "echoslice/render/core/camera.hpp"
#include "echoslice/render/core/render_settings.hpp"
#include "echoslice/render/core/view_defaults.hpp"

namespace echoslice::daemon {

// Not a configuration key: the control API's threshold on the transfer function in force
// (opacity 0 below it), which the viewer's slider sets.
inline constexpr std::string_view kThresholdKey = "render.threshold";
// The presets a command names for render.transfer_function (config/transfer/*.toml, embedded)
// and shadow.transfer_function (the built-in shadow colours); the viewer offers the same.
inline constexpr const auto& kTransferPresets = render::kTransferPresets;
inline constexpr std::array<const char*, 3> kShadowPresets = {"default", "black", "blue"};

// What the render thread renders with; `version` counts accepted commands (0: the
// configuration's settings).
struct ControlledSettings {
  render::RenderSettings settings;
  std::uint32_t capacity = 256;
  std::uint64_t version = 0;
  render::ViewChoices choices = {};  // what the data decide (render::apply_data_defaults)
  double threshold = 0.0;            // render.threshold, for a preset the data decide
};

struct ControlReply {
  unsigned http_status = 200;  // 200 applied; 400 refused (the body says why)
  std::string body;            // JSON: {"ok": true, "version": N} or {"ok": false, "error": …}
};

class Controls {
 public:
  // The settings and store capacity the daemon starts with (its configuration).
  explicit Controls(const RenderOptions& initial);

  // One command document (JSON text). `framed`: the camera of the newest frame, the start
  // of a relative camera move while the settings leave the camera to the default framing.
  ControlReply apply(std::string_view json_text, const std::optional<render::Camera>& framed);
  // A refusal that is not the command's content (no token, too many commands): counted.
  ControlReply refuse(unsigned http_status, const std::string& why);
  // A reloaded configuration: its settings replace every commanded change (presets and the
  // threshold back to "configured" and 0) as a new version. Returns that version.
  std::uint64_t reset(const RenderOptions& configured);

  // For the render thread: the settings when a command changed them after `version`.
  std::optional<ControlledSettings> newer_than(std::uint64_t version) const;
  // The current value of every key the control API sets, with "version" (JSON object text).
  std::string state_json() const;

  std::uint64_t version() const;
  std::uint64_t accepted() const { return accepted_.load(); }
  std::uint64_t refused() const { return refused_.load(); }

 private:
  mutable std::mutex mutex_;
  RenderOptions options_;  // the settings, the capacity, the base transfer function
  render::TransferFunction base_transfer_;  // before render.threshold
  std::string transfer_name_ = "configured";
  std::string shadow_name_ = "configured";
  double threshold_ = 0.0;
  std::uint64_t version_ = 0;
  std::atomic<std::uint64_t> accepted_{0};
  std::atomic<std::uint64_t> refused_{0};
};

}  // namespace echoslice::daemon
