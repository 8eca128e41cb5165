#include "echoslice/daemon/control/controls.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "echoslice/daemon/config/render_config.hpp"

namespace echoslice::daemon {

namespace detail {
// config/transfer/*.toml, embedded at build time (cmake/embed_text_files.cmake).
std::string_view transfer_preset_text(std::string_view file_name);
}  // namespace detail

namespace {

using nlohmann::json;

// Keys a command may set, passed on to the configuration's own checks (render_config.cpp).
// Not here: paths (render.transfer_function takes preset names only, below), and what
// needs a new store (render.tiles, store.time_to_live_s) or new validation (scan.*).
constexpr std::array kConfigurationKeys = {"light.enabled",           "light.tilt",
                                           "light.azimuth",           "light.aperture",
                                           "light.falloff",           "render.skip",
                                           "render.skip_tolerance",   "render.compositing",
                                           "render.planes",           "render.sample_spacing",
                                           "render.background",       "render.width",
                                           "render.height",           "shadow.buffer_divisor",
                                           "shadow.planes_per_step",  "outline.enabled",
                                           "outline.threshold",       "outline.bands",
                                           "outline.band_duration_s", "outline.scale_px",
                                           "outline.colours",         "measures.legend",
                                           "measures.depth_axis",     "measures.grid",
                                           "measures.grid_depth_m",   "camera.eye",
                                           "camera.target",           "camera.up",
                                           "camera.fov_deg",          "camera.ortho_height_m",
                                           "store.capacity"};
constexpr std::array kTransferPresets = {"default", "schools", "ultrasound"};
constexpr std::array kShadowPresets = {"default", "black", "blue"};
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

json vector_json(const glm::dvec3& v) { return json::array({v.x, v.y, v.z}); }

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
        if (key == "render.planes" && value == "auto") {
          // Back to the spacing the data's resolution gives (the viewer's full quality).
          options.settings.planes.reset();
          options.settings.sample_spacing_m.reset();
        } else if (key == "render.threshold") {
          threshold = finite(value, key, 0.0, 1.0);
        } else if (key == "render.transfer_function") {
          const std::string name = value.is_string() ? value.get<std::string>() : value.dump();
          if (!listed(kTransferPresets, name)) {
            refuse_with(fmt::format(
                "{}: \"{}\" is not a preset ({}); files are named in the configuration, not "
                "over the control API",
                key, name, joined(kTransferPresets)));
          }
          auto preset = render::TransferFunction::parse(
              detail::transfer_preset_text(name + ".toml"), "transfer/" + name + ".toml");
          if (!preset) refuse_with(fmt::format("{}: {}", key, preset.error().message));
          base = preset.value();
          transfer_name = name;
        } else if (key == "shadow.transfer_function") {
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
        } else if (listed(kConfigurationKeys, key)) {
          if (!(value.is_number() || value.is_boolean() || value.is_string() || value.is_array())) {
            refuse_with(
                fmt::format("{}: {} is not a value (a number, true/false, a string or "
                            "an array)",
                            key, value.dump()));
          }
          if (key.starts_with("camera.")) explicit_camera();
          try {
            apply_render_value("control", key, value.dump(), options);
          } catch (const ConfigError& error) {
            refuse_with(error.what());
          }
          // Of the two ways to space the planes the last one set wins.
          if (key == "render.planes") options.settings.sample_spacing_m.reset();
          if (key == "camera.fov_deg") options.settings.camera->ortho_height_m.reset();
          if ((key == "render.width" || key == "render.height") &&
              std::max(options.settings.width, options.settings.height) > kLargestControlledSide) {
            refuse_with(fmt::format("{}: at most {} pixels over the control API", key,
                                    kLargestControlledSide));
          }
        } else {
          refuse_with(fmt::format(
              "set: \"{}\" is not a key the control API sets (keys: {}, render.threshold, "
              "render.transfer_function, shadow.transfer_function)",
              key, joined(kConfigurationKeys)));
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
  return ControlledSettings{options_.settings, options_.capacity.value_or(256), version_};
}

std::uint64_t Controls::version() const {
  std::lock_guard lock(mutex_);
  return version_;
}

std::string Controls::state_json() const {
  std::lock_guard lock(mutex_);
  const render::RenderSettings& s = options_.settings;
  json state = {
      {"version", version_},
      {"light.enabled", s.light.enabled},
      {"light.tilt", s.light.tilt_deg},
      {"light.azimuth", s.light.azimuth_deg},
      {"light.aperture", s.light.aperture_deg},
      {"light.falloff", s.light.falloff == render::Falloff::Gaussian ? "gaussian" : "linear"},
      {"render.threshold", threshold_},
      {"render.transfer_function", transfer_name_},
      {"shadow.transfer_function", shadow_name_},
      {"render.skip", s.skip},
      {"render.compositing",
       s.compositing == render::Compositing::AlphaBlend ? "alpha" : "overwrite"},
      {"render.width", s.width},
      {"render.height", s.height},
      {"render.background", vector_json(s.background)},
      {"render.planes", s.planes ? json(*s.planes) : json(nullptr)},
      {"render.sample_spacing", s.sample_spacing_m ? json(*s.sample_spacing_m) : json(nullptr)},
      {"render.skip_tolerance", s.skip_tolerance_m ? json(*s.skip_tolerance_m) : json(nullptr)},
      {"shadow.buffer_divisor", s.shadows.buffer_divisor},
      {"outline.enabled", s.outlines.enabled},
      {"outline.threshold", s.outlines.threshold},
      {"outline.bands", s.outlines.bands},
      {"outline.band_duration_s", s.outlines.band_duration_s},
      {"outline.scale_px", s.outlines.scale_px},
      {"measures.legend", s.measures.legend},
      {"measures.depth_axis", s.measures.depth_axis},
      {"measures.grid", s.measures.grid},
      {"measures.grid_depth_m",
       s.measures.grid_depth_m ? json(*s.measures.grid_depth_m) : json(nullptr)},
      {"store.capacity", options_.capacity.value_or(256u)},
  };
  if (s.camera) {
    state["camera"] = "explicit";
    state["camera.eye"] = vector_json(s.camera->eye);
    state["camera.target"] = vector_json(s.camera->target);
    state["camera.up"] = vector_json(s.camera->up);
    state["camera.fov_deg"] = s.camera->vertical_fov_deg;
    state["camera.ortho_height_m"] =
        s.camera->ortho_height_m ? json(*s.camera->ortho_height_m) : json(nullptr);
  } else {
    state["camera"] = "default";  // framing the live scans, following them as they grow
  }
  return state.dump(-1, ' ', false, json::error_handler_t::replace);
}

}  // namespace echoslice::daemon
