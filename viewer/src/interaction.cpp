#include "echoslice/viewer/interaction.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "echoslice/daemon/config/config_keys.hpp"
#include "echoslice/daemon/control/controls.hpp"

namespace echoslice::viewer {

namespace {

using daemon::kThresholdKey;
using nlohmann::json;
namespace keys = daemon::keys;
using daemon::kShadowPresets;
using daemon::kTransferPresets;

template <std::size_t N>
std::string next_of(const std::array<const char*, N>& names, const std::string& current) {
  for (std::size_t i = 0; i < N; ++i) {
    if (current == names[i]) return names[(i + 1) % N];
  }
  return names[0];
}

}  // namespace

Interaction::Interaction(InteractionOptions options) : options_(options) {}

void Interaction::adopt(const std::string& controls_json) {
  const json c = json::parse(controls_json, nullptr, false);
  if (!c.is_object()) return;
  state_.shadows = c.value(keys::light_enabled, state_.shadows);
  state_.outlines = c.value(keys::outline_enabled, state_.outlines);
  state_.legend = c.value(keys::measures_legend, state_.legend);
  state_.grid = c.value(keys::measures_grid, state_.grid);
  state_.light_tilt_deg = c.value(keys::light_tilt, state_.light_tilt_deg);
  state_.light_azimuth_deg = c.value(keys::light_azimuth, state_.light_azimuth_deg);
  state_.light_aperture_deg = c.value(keys::light_aperture, state_.light_aperture_deg);
  state_.threshold = c.value(kThresholdKey, state_.threshold);
  // "auto": the value the data decided, from /status "view" (adopt_view).
  if (c.contains(keys::outline_threshold) && c[keys::outline_threshold].is_number()) {
    state_.outline_threshold = c[keys::outline_threshold].get<double>();
  }
  state_.transfer_preset = c.value(keys::render_transfer_function, state_.transfer_preset);
  state_.shadow_preset = c.value(keys::shadow_transfer_function, state_.shadow_preset);
}

void Interaction::adopt_view(const std::string& view_json) {
  const json v = json::parse(view_json, nullptr, false);
  if (v.is_object() && v.contains("outline_threshold") && v["outline_threshold"].is_number()) {
    state_.outline_threshold = v["outline_threshold"].get<double>();
  }
}

void Interaction::handle(const render::InputEvent& event, const render::PresentedRect& frame) {
  frame_ = frame;
  switch (event.kind) {
    case render::InputEvent::Kind::Button:
      cursor_x_ = event.x;
      cursor_y_ = event.y;
      if (event.pressed && !drag_) {
        const DragKind kind =
            event.button == 0 ? (event.shift ? DragKind::Light : DragKind::Orbit) : DragKind::Pan;
        drag_ = Drag{kind, event.button, event.x, event.y};
      } else if (!event.pressed && drag_ && drag_->button == event.button) {
        flush_drag_ = true;
      }
      break;
    case render::InputEvent::Kind::Move:
      cursor_x_ = event.x;
      cursor_y_ = event.y;
      break;
    case render::InputEvent::Kind::Scroll:
      pending_zoom_ *= std::pow(options_.zoom_per_notch, event.scroll);
      break;
    case render::InputEvent::Kind::Character:
      key(event.codepoint);
      break;
    case render::InputEvent::Kind::Escape:
      pending_.quit = true;
      break;
  }
}

Actions Interaction::flush() {
  json camera = json::object();
  if (drag_) {
    const double dx = cursor_x_ - drag_->x;
    const double dy = cursor_y_ - drag_->y;
    if (dx != 0.0 || dy != 0.0) {
      switch (drag_->kind) {
        case DragKind::Orbit:
          // The scene follows the cursor: dragging right turns it right, so the eye goes left.
          camera["orbit_deg"] = {-dx * options_.orbit_deg_per_px, dy * options_.orbit_deg_per_px};
          break;
        case DragKind::Pan: {
          const double height = std::max(1.0, frame_.height);
          camera["pan"] = {-dx / height, dy / height};  // the content follows the cursor
          break;
        }
        case DragKind::Light: {
          state_.light_azimuth_deg =
              std::remainder(state_.light_azimuth_deg + dx * options_.light_deg_per_px, 360.0);
          // In front of the volume, short of the limit the cone's aperture sets.
          state_.light_tilt_deg = std::clamp(state_.light_tilt_deg - dy * options_.light_deg_per_px,
                                             0.0, 89.0 - state_.light_aperture_deg);
          light_moved_ = true;
          break;
        }
      }
      drag_->x = cursor_x_;
      drag_->y = cursor_y_;
    }
  }
  if (pending_zoom_ != 1.0) {
    camera["zoom"] = pending_zoom_;
    pending_zoom_ = 1.0;
  }
  if (!camera.empty()) pending_.commands.push_back(json{{"camera", camera}}.dump());
  if (light_moved_) {
    light_moved_ = false;
    pending_.commands.push_back(json{{"set",
                                      {{keys::light_tilt, state_.light_tilt_deg},
                                       {keys::light_azimuth, state_.light_azimuth_deg}}}}
                                    .dump());
  }
  if (flush_drag_) {
    flush_drag_ = false;
    drag_.reset();
  }
  return std::exchange(pending_, {});
}

void Interaction::queue_set(std::string_view key, const std::string& json_value) {
  pending_.commands.push_back(fmt::format(R"({{"set": {{"{}": {}}}}})", key, json_value));
}

void Interaction::set_light(double tilt_deg, double azimuth_deg, double aperture_deg) {
  state_.light_tilt_deg = tilt_deg;
  state_.light_azimuth_deg = azimuth_deg;
  state_.light_aperture_deg = aperture_deg;
  pending_.commands.push_back(json{{"set",
                                    {{keys::light_tilt, tilt_deg},
                                     {keys::light_azimuth, azimuth_deg},
                                     {keys::light_aperture, aperture_deg}}}}
                                  .dump());
}

void Interaction::set_threshold(double threshold) {
  state_.threshold = std::clamp(threshold, 0.0, 1.0);
  queue_set(kThresholdKey, json(state_.threshold).dump());
}

void Interaction::set_outline_threshold(double threshold) {
  state_.outline_threshold = std::clamp(threshold, 0.0, 1.0);
  queue_set(keys::outline_threshold, json(state_.outline_threshold).dump());
}

void Interaction::set_transfer_preset(const std::string& name) {
  state_.transfer_preset = name;
  queue_set(keys::render_transfer_function, json(name).dump());
}

void Interaction::set_shadow_preset(const std::string& name) {
  state_.shadow_preset = name;
  queue_set(keys::shadow_transfer_function, json(name).dump());
}

void Interaction::set_toggle(std::string_view key, bool on) {
  if (key == keys::light_enabled) state_.shadows = on;
  if (key == keys::outline_enabled) state_.outlines = on;
  if (key == keys::measures_legend) state_.legend = on;
  if (key == keys::measures_grid) state_.grid = on;
  queue_set(key, on ? "true" : "false");
}

void Interaction::reset_camera() { pending_.commands.push_back(R"({"camera": "reset"})"); }

void Interaction::key(char32_t codepoint) {
  switch (codepoint) {
    case U's':
      pending_.screenshot = true;
      break;
    case U'q':
      pending_.quit = true;
      break;
    case U'u':
      pending_.toggle_panel = true;
      break;
    case U'h':
      set_toggle(keys::light_enabled, !state_.shadows);
      break;
    case U'o':
      set_toggle(keys::outline_enabled, !state_.outlines);
      break;
    case U'l':
      set_toggle(keys::measures_legend, !state_.legend);
      break;
    case U'g':
      set_toggle(keys::measures_grid, !state_.grid);
      break;
    case U'r':
      reset_camera();
      break;
    case U'+':
    case U'=':
      set_threshold(state_.threshold + options_.threshold_step);
      break;
    case U'-':
      set_threshold(state_.threshold - options_.threshold_step);
      break;
    case U']':
      set_outline_threshold(state_.outline_threshold + options_.threshold_step);
      break;
    case U'[':
      set_outline_threshold(state_.outline_threshold - options_.threshold_step);
      break;
    case U't':
      set_transfer_preset(next_of(kTransferPresets, state_.transfer_preset));
      break;
    case U'p':
      set_shadow_preset(next_of(kShadowPresets, state_.shadow_preset));
      break;
    default:
      break;
  }
}

std::string Interaction::shortcuts() {
  return "  drag               orbit about the target\n"
         "  right/middle drag  pan\n"
         "  wheel              zoom\n"
         "  shift + drag       move the light (tilt up/down, azimuth left/right)\n"
         "  h                  shadows on/off\n"
         "  o                  outlines on/off\n"
         "  l                  legend on/off\n"
         "  g                  depth grid on/off\n"
         "  + / -              threshold up/down (what the transfer function hides)\n"
         "  ] / [              outline threshold up/down (what the outlines ring)\n"
         "  t                  next transfer-function preset\n"
         "  p                  next shadow preset\n"
         "  r                  reset the view\n"
         "  s                  save a screenshot\n"
         "  u                  show/hide the panel\n"
         "  q, Escape          quit\n";
}

}  // namespace echoslice::viewer
