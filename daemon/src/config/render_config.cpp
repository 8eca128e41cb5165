#include "echoslice/daemon/config/render_config.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <map>
#include <optional>
#include <vector>

#include <fmt/format.h>
#include <toml++/toml.h>

#include "config_values.hpp"

namespace echoslice::daemon {

namespace {

using namespace config;

// Light keys are checked together: a tilt is valid only with the aperture in force.
void set_light(RenderOptions& options, const Where& where,
               const std::function<void(render::Light&)>& change) {
  render::Light light = options.settings.light;
  change(light);
  const io::Status valid = render::validate_light(light);
  if (!valid) fail(where, valid.error().message);
  options.settings.light = light;
}

// A camera set key by key starts with neither eye nor target (both are required).
render::Camera& camera_of(RenderOptions& options) {
  if (!options.settings.camera || !options.camera_from_config) {
    render::Camera camera;
    camera.eye = glm::dvec3(std::numeric_limits<double>::quiet_NaN());
    camera.target = glm::dvec3(std::numeric_limits<double>::quiet_NaN());
    options.settings.camera = camera;
    options.camera_from_config = true;
  }
  return *options.settings.camera;
}

using Setter = std::function<void(const toml::node&, const Where&, RenderOptions&,
                                  const std::filesystem::path& base)>;

const std::map<std::string, Setter, std::less<>>& setters() {
  static const std::map<std::string, Setter, std::less<>> kSetters = {
      {"render.width", [](const auto& n, const auto& w, auto& o,
                          const auto&) { o.settings.width = positive_integer(n, w, 16384); }},
      {"render.height", [](const auto& n, const auto& w, auto& o,
                           const auto&) { o.settings.height = positive_integer(n, w, 16384); }},
      {"render.planes", [](const auto& n, const auto& w, auto& o,
                           const auto&) { o.settings.planes = positive_integer(n, w, 8192); }},
      {"render.sample_spacing",
       [](const auto& n, const auto& w, auto& o, const auto&) {
         o.settings.sample_spacing_m = positive_number(n, w);
       }},
      {"render.skip", [](const auto& n, const auto& w, auto& o,
                         const auto&) { o.settings.skip = positive_integer(n, w, 1u << 20); }},
      {"render.skip_tolerance",
       [](const auto& n, const auto& w, auto& o, const auto&) {
         o.settings.skip_tolerance_m = positive_number(n, w);
       }},
      {"render.tiles", [](const auto& n, const auto& w, auto& o,
                          const auto&) { o.tile_grid = positive_integer(n, w, 64); }},
      {"render.compositing",
       [](const auto& n, const auto& w, auto& o, const auto&) {
         const std::string mode = text(n, w, "\"alpha\" or \"overwrite\"");
         if (mode == "alpha") {
           o.settings.compositing = render::Compositing::AlphaBlend;
         } else if (mode == "overwrite") {
           o.settings.compositing = render::Compositing::Overwrite;
         } else {
           fail(w, fmt::format("is \"{}\" (must be \"alpha\" or \"overwrite\")", mode));
         }
       }},
      {"render.background",
       [](const auto& n, const auto& w, auto& o, const auto&) {
         const glm::dvec3 c = vector3(n, w);
         for (int i = 0; i < 3; ++i) {
           if (!(c[i] >= 0.0 && c[i] <= 1.0)) fail(w, "colour components must lie in [0, 1]");
         }
         o.settings.background = c;
       }},
      {"render.transfer_function",
       [](const auto& n, const auto& w, auto& o, const auto& base) {
         std::filesystem::path file = text(n, w, "a transfer-function file");
         if (file.is_relative()) file = base / file;
         auto transfer = render::TransferFunction::from_file(file);
         if (!transfer) fail(w, transfer.error().message);
         o.settings.transfer = transfer.value();
       }},
      {"light.enabled", [](const auto& n, const auto& w, auto& o,
                           const auto&) { o.settings.light.enabled = boolean(n, w); }},
      {"light.tilt",
       [](const auto& n, const auto& w, auto& o, const auto&) {
         const double tilt = finite_number(n, w);
         set_light(o, w, [&](render::Light& l) { l.tilt_deg = tilt; });
       }},
      {"light.azimuth",
       [](const auto& n, const auto& w, auto& o, const auto&) {
         const double azimuth = finite_number(n, w);
         set_light(o, w, [&](render::Light& l) { l.azimuth_deg = azimuth; });
       }},
      {"light.aperture",
       [](const auto& n, const auto& w, auto& o, const auto&) {
         const double aperture = finite_number(n, w);
         set_light(o, w, [&](render::Light& l) { l.aperture_deg = aperture; });
       }},
      {"light.falloff",
       [](const auto& n, const auto& w, auto& o, const auto&) {
         const std::string name = text(n, w, "\"gaussian\" or \"linear\"");
         if (name == "gaussian") {
           o.settings.light.falloff = render::Falloff::Gaussian;
         } else if (name == "linear") {
           o.settings.light.falloff = render::Falloff::Linear;
         } else {
           fail(w, fmt::format("is \"{}\" (must be \"gaussian\" or \"linear\")", name));
         }
       }},
      {"shadow.transfer_function",
       [](const auto& n, const auto& w, auto& o, const auto& base) {
         const std::string name = text(n, w, "black, blue, default, or a .toml file");
         auto preset = render::ShadowTransferFunction::preset(name);
         if (preset) {
           o.settings.shadows.transfer = preset.value();
           return;
         }
         std::filesystem::path file = name;
         if (file.extension() != ".toml") fail(w, preset.error().message);
         if (file.is_relative()) file = base / file;
         auto loaded = render::ShadowTransferFunction::from_file(file);
         if (!loaded) fail(w, loaded.error().message);
         o.settings.shadows.transfer = loaded.value();
       }},
      {"shadow.buffer_divisor",
       [](const auto& n, const auto& w, auto& o, const auto&) {
         o.settings.shadows.buffer_divisor = positive_integer(n, w, 16);
       }},
      {"shadow.planes_per_step",
       [](const auto& n, const auto& w, auto& o, const auto&) {
         o.settings.shadows.planes_per_step = positive_integer(n, w, 64);
       }},
      {"outline.enabled", [](const auto& n, const auto& w, auto& o,
                             const auto&) { o.settings.outlines.enabled = boolean(n, w); }},
      {"outline.threshold",
       [](const auto& n, const auto& w, auto& o, const auto&) {
         const double t = finite_number(n, w);
         if (!(t >= 0.0 && t <= 1.0)) fail(w, "must be an intensity in [0, 1]");
         o.settings.outlines.threshold = t;
       }},
      {"outline.bands",
       [](const auto& n, const auto& w, auto& o, const auto&) {
         const std::uint32_t bands = positive_integer(n, w, 16);
         if (!o.settings.outlines.band_colours.empty() &&
             o.settings.outlines.band_colours.size() != bands) {
           fail(w, fmt::format("is {}, but outline.colours lists {} colours", bands,
                               o.settings.outlines.band_colours.size()));
         }
         o.settings.outlines.bands = bands;
       }},
      {"outline.band_duration_s",
       [](const auto& n, const auto& w, auto& o, const auto&) {
         o.settings.outlines.band_duration_s = positive_number(n, w);
       }},
      {"outline.scale_px",
       [](const auto& n, const auto& w, auto& o, const auto&) {
         const double scale = positive_number(n, w);
         if (scale > 64.0) fail(w, "must be at most 64 pixels");
         o.settings.outlines.scale_px = scale;
       }},
      {"outline.colours",
       [](const auto& n, const auto& w, auto& o, const auto&) {
         const toml::array* array = n.as_array();
         if (array == nullptr || array->empty() || array->size() > 16) {
           fail(w, "must be an array of 1 to 16 [r, g, b] colours, most recent band first");
         }
         std::vector<glm::dvec3> colours;
         for (std::size_t i = 0; i < array->size(); ++i) {
           const Where at{w.source, w.line, fmt::format("{}[{}]", w.key, i)};
           const glm::dvec3 c = vector3(*array->get(i), at);
           for (int k = 0; k < 3; ++k) {
             if (!(c[k] >= 0.0 && c[k] <= 1.0)) fail(at, "colour components must lie in [0, 1]");
           }
           colours.push_back(c);
         }
         o.settings.outlines.band_colours = colours;
         o.settings.outlines.bands = static_cast<std::uint32_t>(colours.size());
       }},
      {"measures.legend", [](const auto& n, const auto& w, auto& o,
                             const auto&) { o.settings.measures.legend = boolean(n, w); }},
      {"measures.depth_axis", [](const auto& n, const auto& w, auto& o,
                                 const auto&) { o.settings.measures.depth_axis = boolean(n, w); }},
      {"measures.grid", [](const auto& n, const auto& w, auto& o,
                           const auto&) { o.settings.measures.grid = boolean(n, w); }},
      {"measures.grid_depth_m",
       [](const auto& n, const auto& w, auto& o, const auto&) {
         const double depth = finite_number(n, w);
         if (depth < 0.0) fail(w, "must be a depth in metres (≥ 0, below z = 0)");
         o.settings.measures.grid_depth_m = depth;
       }},
      {"camera.eye", [](const auto& n, const auto& w, auto& o,
                        const auto&) { camera_of(o).eye = vector3(n, w); }},
      {"camera.target", [](const auto& n, const auto& w, auto& o,
                           const auto&) { camera_of(o).target = vector3(n, w); }},
      {"camera.up",
       [](const auto& n, const auto& w, auto& o, const auto&) { camera_of(o).up = vector3(n, w); }},
      {"camera.fov_deg",
       [](const auto& n, const auto& w, auto& o, const auto&) {
         const double fov = positive_number(n, w);
         if (fov >= 180.0) fail(w, "must be below 180 degrees");
         camera_of(o).vertical_fov_deg = fov;
       }},
      {"camera.ortho_height_m",
       [](const auto& n, const auto& w, auto& o, const auto&) {
         camera_of(o).ortho_height_m = positive_number(n, w);
       }},
      {"store.capacity", [](const auto& n, const auto& w, auto& o,
                            const auto&) { o.capacity = positive_integer(n, w, 1u << 16); }},
      {"store.time_to_live_s", [](const auto& n, const auto& w, auto& o,
                                  const auto&) { o.time_to_live_s = positive_number(n, w); }},
      {"scan.max_width",
       [](const auto& n, const auto& w, auto& o,
          const auto&) { o.limits.max_width = positive_integer(n, w, 1u << 20); }},
      {"scan.max_height",
       [](const auto& n, const auto& w, auto& o,
          const auto&) { o.limits.max_height = positive_integer(n, w, 1u << 20); }},
      {"scan.orthonormal_tolerance",
       [](const auto& n, const auto& w, auto& o,
          const auto&) { o.limits.orthonormal_tolerance = positive_number(n, w); }},
  };
  return kSetters;
}

std::string known_keys_of(std::string_view section) {
  std::string keys;
  for (const auto& [key, setter] : setters()) {
    if (section.empty() || key.starts_with(std::string(section) + ".")) {
      keys += (keys.empty() ? "" : ", ") + key;
    }
  }
  return keys;
}

void apply(const std::string& key, const toml::node& node, const Where& where,
           RenderOptions& options, const std::filesystem::path& base) {
  const auto it = setters().find(key);
  if (it == setters().end()) {
    const std::string section = key.substr(0, key.find('.'));
    const std::string known = known_keys_of(section);
    fail(where, fmt::format("unknown key (known: {})", known.empty() ? known_keys_of("") : known));
  }
  it->second(node, where, options, base);
}

}  // namespace

void apply_render_config_file(const std::filesystem::path& file, RenderOptions& options) {
  toml::table table;
  try {
    table = toml::parse_file(file.string());
  } catch (const toml::parse_error& error) {
    throw ConfigError(fmt::format("{}:{}: not valid TOML: {}", file.string(),
                                  error.source().begin.line, error.description()));
  }
  const std::filesystem::path base = file.parent_path();
  for (const auto& [section, node] : table) {
    if (std::find(kDaemonOnlySections.begin(), kDaemonOnlySections.end(), section.str()) !=
        kDaemonOnlySections.end()) {
      continue;  // the daemon's
    }
    const toml::table* keys = node.as_table();
    if (keys == nullptr) {
      fail({file.string(), static_cast<int>(node.source().begin.line), std::string(section.str())},
           "must be a section ([render], [camera], [light], [shadow], [outline], [measures], "
           "[store] or [scan])");
    }
    for (const auto& [key, value] : *keys) {
      const std::string full = fmt::format("{}.{}", section.str(), key.str());
      apply(full, value, {file.string(), static_cast<int>(value.source().begin.line), full},
            options, base);
    }
  }
}

void apply_render_override(std::string_view assignment, RenderOptions& options) {
  const auto equals = assignment.find('=');
  if (equals == std::string_view::npos || equals == 0) {
    throw ConfigError(fmt::format("--set {}: expected section.key=value", assignment));
  }
  apply_render_value("--set", assignment.substr(0, equals), assignment.substr(equals + 1), options);
}

void apply_render_value(std::string_view source, std::string_view key, std::string_view toml_value,
                        RenderOptions& options) {
  const std::string name(key);
  const std::string value(toml_value);
  const Where where{std::string(source), std::nullopt, name};
  toml::table parsed;
  try {
    parsed = toml::parse("value = " + value);
  } catch (const toml::parse_error&) {
    // A bare word such as `overwrite` is a string.
    parsed = toml::table{{"value", value}};
  }
  apply(name, *parsed.get("value"), where, options, std::filesystem::current_path());
}

}  // namespace echoslice::daemon
