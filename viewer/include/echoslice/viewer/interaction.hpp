#pragma once
// The viewer's input → control commands (docs/protocol.md, "Control"), GL-free and
// window-free so that it is tested without either. Mouse moves are coalesced: a drag becomes
// at most one command per displayed frame (flush). What a moving view costs is the daemon's
// frame-time budget's to hold (docs/rendering.md, "Frame budget"): a drag sends camera moves
// only, and the frames come degraded while it moves and exact once it is still.

#include <array>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "echoslice/render/core/window_input.hpp"

namespace echoslice::viewer {

// The settings the panel shows and the shortcuts toggle; the first commands set them.
struct ViewState {
  bool shadows = true;
  bool outlines = false;
  bool legend = true;
  bool grid = false;
  double light_tilt_deg = 25.0;
  double light_azimuth_deg = 12.0;
  double light_aperture_deg = 10.0;
  double threshold = 0.0;
  double outline_threshold = 0.75;  // outline.threshold: Paper D's threshold browsing
  std::string transfer_preset = "default";
  std::string shadow_preset = "default";
};

struct InteractionOptions {
  double orbit_deg_per_px = 0.4;
  double zoom_per_notch = 1.15;
  double light_deg_per_px = 0.3;
  double threshold_step = 0.05;
};

// What the application does besides sending commands.
struct Actions {
  std::vector<std::string> commands;  // JSON, in order
  bool screenshot = false;
  bool quit = false;
  bool toggle_panel = false;
};

class Interaction {
 public:
  explicit Interaction(InteractionOptions options = {});

  // The settings in force (from the controls' state: the daemon's or the local pipeline's
  // "controls" object, JSON text); unknown or missing keys keep their defaults.
  void adopt(const std::string& controls_json);
  // /status "view": the outline threshold in force where the controls say "auto".
  void adopt_view(const std::string& view_json);

  // One input event; `frame` is where the frame lies in the window (drags scale by it).
  void handle(const render::InputEvent& event, const render::PresentedRect& frame);
  // The commands (and actions) gathered since the last flush: at most one camera move and
  // one light move however many cursor moves came.
  Actions flush();

  // The panel's changes, as commands (queued for flush).
  void set_light(double tilt_deg, double azimuth_deg, double aperture_deg);
  void set_threshold(double threshold);
  void set_outline_threshold(double threshold);
  void set_transfer_preset(const std::string& name);
  void set_shadow_preset(const std::string& name);
  void set_toggle(std::string_view key, bool on);  // light.enabled, outline.enabled, …
  void reset_camera();

  const ViewState& state() const { return state_; }
  bool dragging() const { return drag_.has_value(); }
  // The shortcuts, one per line ("s  save a screenshot"), for --help and the panel.
  static std::string shortcuts();

 private:
  enum class DragKind { Orbit, Pan, Light };
  struct Drag {
    DragKind kind;
    int button;
    double x, y;  // where the cursor was at the last flush
  };
  void key(char32_t codepoint);
  void queue_set(std::string_view key, const std::string& json_value);

  InteractionOptions options_;
  ViewState state_;
  std::optional<Drag> drag_;
  double cursor_x_ = 0.0, cursor_y_ = 0.0;
  render::PresentedRect frame_;
  double pending_zoom_ = 1.0;
  bool light_moved_ = false;
  bool flush_drag_ = false;  // the button came up: end the drag at the next flush
  Actions pending_;
};

}  // namespace echoslice::viewer
