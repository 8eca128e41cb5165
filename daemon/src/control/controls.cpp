#include "echoslice/daemon/control/controls.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "echoslice/daemon/config/config_keys.hpp"
#include "echoslice/daemon/config/render_config.hpp"

namespace echoslice::daemon {

namespace {

using nlohmann::json;

// A command sets the keys config_keys.inc marks Set, with the configuration's own checks
// (render_config.cpp), and names a preset for those marked Preset — never a file. Not here:
// what needs a new store or new validation (render.tiles, store.time_to_live_s, scan.*).
const ConfigKey* control_key(std::string_view name) {
  const auto key = std::find_if(kRenderKeys.begin(), kRenderKeys.end(),
                                [&](const ConfigKey& k) { return k.name == name; });
  return key == kRenderKeys.end() || key->control == KeyControl::No ? nullptr : &*key;
}

std::string control_key_names() {
  std::string names;
  for (const ConfigKey& key : kRenderKeys) {
    if (key.control != KeyControl::No)
      names += fmt::format("{}{}", names.empty() ? "" : ", ", key.name);
  }
  return names + ", " + std::string(kThresholdKey);
}

// A frame far larger than a viewer's window costs every client; the configuration may
// set more (up to 16384) for `echoslice render`.
constexpr std::uint32_t kLargestControlledSide = 4096;

// Refusals are values here: they go back to the client, not up the stack.
struct Refusal {
  std::string message;
};

[[noreturn]] void refuse_with(std::string message) { throw Refusal{std::move(message)}; }

template <std::size_t N>
bool listed(const std::array<const char*, N>& names, std::string_view name) {
  return std::any_of(names.begin(), names.end(), [&](const char* n) { return name == n; });
}

template <std::size_t N>
std::string joined(const std::array<const char*, N>& names) {
  std::string text;
  for (const char* n : names) text += (text.empty() ? "" : ", ") + std::string(n);
  return text;
}

double finite(const json& value, const std::string& where, double lo, double hi) {
  if (!value.is_number() || !std::isfinite(value.get<double>()) || value.get<double>() < lo ||
      value.get<double>() > hi) {
    refuse_with(
        fmt::format("{}: must be a number from {} to {} (is {})", where, lo, hi, value.dump()));
  }
  return value.get<double>();
}

}  // namespace

Controls::Controls(const RenderOptions& initial)
    : options_(initial), base_transfer_(initial.settings.transfer) {}

ControlReply Controls::apply(std::string_view json_text,
                             const std::optional<render::Camera>& framed) {
  try {
    json command;
    try {
      command = json::parse(json_text);
    } catch (const json::exception& error) {  // parse_error, and out_of_range for 1e400
      refuse_with(fmt::format("not JSON: {}", error.what()));
    }
    if (!command.is_object() || command.empty()) {
      refuse_with(R"(a command is a JSON object with "set" and/or "camera")");
    }
    for (const auto& [key, value] : command.items()) {
      if (key != "set" && key != "camera") {
        refuse_with(fmt::format(R"(unknown command "{}" (known: "set", "camera"))", key));
      }
    }
    std::lock_guard lock(mutex_);
    // Applied to copies: a command that fails anywhere changes nothing.
    RenderOptions options = options_;
    render::TransferFunction base = base_transfer_;
    std::string transfer_name = transfer_name_;
    std::string shadow_name = shadow_name_;
    double threshold = threshold_;
    // Keys are applied one after the other onto the camera in force: the default framing
    // becomes an explicit camera that the keys then change.
    const auto explicit_camera = [&] {
      if (!options.settings.camera) {
        if (!framed) refuse_with("camera: no frame rendered yet to move from; try again shortly");
        options.settings.camera = *framed;
      }
      options.camera_from_config = true;
    };

    if (command.contains("set")) {
      const json& set = command["set"];
      if (!set.is_object() || set.empty()) {
        refuse_with(R"("set" must be an object of configuration keys and values)");
      }
      for (const auto& [key, value] : set.items()) {
        const ConfigKey* config_key = control_key(key);
        if (key == keys::render_planes && value == "auto") {
          // Back to the spacing the data's resolution gives (the viewer's full quality).
          options.settings.planes.reset();
          options.settings.sample_spacing_m.reset();
        } else if (key == kThresholdKey) {
          threshold = finite(value, key, 0.0, 1.0);
        } else if (key == keys::render_transfer_function) {
          const std::string name = value.is_string() ? value.get<std::string>() : value.dump();
          if (!listed(kTransferPresets, name)) {
            refuse_with(fmt::format(
                "{}: \"{}\" is not a preset ({}); files are named in the configuration, not "
                "over the control API",
                key, name, joined(kTransferPresets)));
          }
          auto preset = render::transfer_preset(name);
          if (!preset) refuse_with(fmt::format("{}: {}", key, preset.error().message));
          base = preset.value();
          options.choices.transfer = true;
          options.choices.transfer_is_file = false;
          transfer_name = name;
        } else if (key == keys::shadow_transfer_function) {
          const std::string name = value.is_string() ? value.get<std::string>() : value.dump();
          auto preset = render::ShadowTransferFunction::preset(name);
          if (!listed(kShadowPresets, name) || !preset) {
            refuse_with(fmt::format(
                "{}: \"{}\" is not a preset ({}); files are named in the configuration, not "
                "over the control API",
                key, name, joined(kShadowPresets)));
          }
          options.settings.shadows.transfer = preset.value();
          shadow_name = name;
        } else if (config_key != nullptr && config_key->control == KeyControl::Set) {
          if (!(value.is_number() || value.is_boolean() || value.is_string() || value.is_array())) {
            refuse_with(
                fmt::format("{}: {} is not a value (a number, true/false, a string or "
                            "an array)",
                            key, value.dump()));
          }
          if (section_of(key) == section_of(keys::camera_eye)) explicit_camera();
          try {
            apply_render_json_value("control", key, value, options);
          } catch (const ConfigError& error) {
            refuse_with(error.what());
          }
          // Of the two ways to space the planes the last one set wins.
          if (key == keys::render_planes) options.settings.sample_spacing_m.reset();
          if (key == keys::camera_fov_deg) options.settings.camera->ortho_height_m.reset();
          if ((key == keys::render_width || key == keys::render_height) &&
              std::max(options.settings.width, options.settings.height) > kLargestControlledSide) {
            refuse_with(fmt::format("{}: at most {} pixels over the control API", key,
                                    kLargestControlledSide));
          }
        } else {
          refuse_with(fmt::format("set: \"{}\" is not a key the control API sets (keys: {})", key,
                                  control_key_names()));
        }
      }
    }

    if (command.contains("camera")) {
      const json& camera = command["camera"];
      if (camera == "reset") {
        options.settings.camera.reset();  // the default framing, following the data again
        options.camera_from_config = false;
      } else if (camera.is_object() && !camera.empty()) {
        explicit_camera();
        render::Camera moved = *options.settings.camera;
        for (const auto& [key, value] : camera.items()) {
          const std::string where = "camera." + key;
          if (key == "orbit_deg" || key == "pan") {
            if (!value.is_array() || value.size() != 2) {
              refuse_with(fmt::format("{}: must be an array of 2 numbers", where));
            }
            const double limit = key == "pan" ? 10.0 : 360.0;
            const double a = finite(value[0], where + "[0]", -limit, limit);
            const double b = finite(value[1], where + "[1]", -limit, limit);
            moved = key == "pan" ? render::panned(moved, a, b) : render::orbited(moved, a, b);
          } else if (key == "zoom") {
            moved = render::zoomed(moved, finite(value, where, 0.01, 100.0));
          } else {
            refuse_with(fmt::format(
                R"({}: unknown (a camera command has "orbit_deg", "zoom", "pan", or is "reset"))",
                where));
          }
        }
        options.settings.camera = moved;
      } else {
        refuse_with(R"("camera" must be "reset" or an object with "orbit_deg", "zoom", "pan")");
      }
    }

    options.settings.transfer = base.thresholded(threshold);
    options_ = std::move(options);
    base_transfer_ = std::move(base);
    transfer_name_ = std::move(transfer_name);
    shadow_name_ = std::move(shadow_name);
    threshold_ = threshold;
    ++version_;
    accepted_.fetch_add(1);
    return {200, json{{"ok", true}, {"version", version_}}.dump()};
  } catch (const Refusal& refusal) {
    return refuse(400, refusal.message);
  } catch (const json::exception& error) {  // a value of a type the checks above let through
    return refuse(400, fmt::format("malformed command: {}", error.what()));
  }
}

ControlReply Controls::refuse(unsigned http_status, const std::string& why) {
  refused_.fetch_add(1);
  // The message may quote the command's bytes, which need not be UTF-8: replaced, not thrown.
  return {http_status,
          json{{"ok", false}, {"error", why}}.dump(-1, ' ', false, json::error_handler_t::replace)};
}

std::uint64_t Controls::reset(const RenderOptions& configured) {
  std::lock_guard lock(mutex_);
  options_ = configured;
  base_transfer_ = configured.settings.transfer;
  transfer_name_ = "configured";
  shadow_name_ = "configured";
  threshold_ = 0.0;
  return ++version_;
}

std::optional<ControlledSettings> Controls::newer_than(std::uint64_t version) const {
  std::lock_guard lock(mutex_);
  if (version_ <= version) return std::nullopt;
  return ControlledSettings{options_.settings, options_.capacity.value_or(256), version_,
                            options_.choices, threshold_};
}

std::uint64_t Controls::version() const {
  std::lock_guard lock(mutex_);
  return version_;
}

std::string Controls::state_json() const {
  std::lock_guard lock(mutex_);
  const render::RenderSettings& s = options_.settings;
  // Every key a command sets, as the configuration reads it back; presets by name; camera
  // keys only for an explicit camera.
  json state = {{"version", version_},
                {kThresholdKey, threshold_},
                {keys::render_transfer_function, transfer_name_},
                {keys::shadow_transfer_function, shadow_name_},
                {"camera", s.camera ? "explicit" : "default"}};
  for (const ConfigKey& key : kRenderKeys) {
    if (key.control != KeyControl::Set) continue;
    if (!s.camera && section_of(key.name) == section_of(keys::camera_eye)) continue;
    state[std::string(key.name)] = render_key_value(key.name, options_);
  }
  if (!options_.capacity) state[std::string(keys::store_capacity)] = 256u;
  return state.dump(-1, ' ', false, json::error_handler_t::replace);
}

}  // namespace echoslice::daemon
