// The render keys' setters and getters (key_access.hpp), one pair per key of
// config_keys.inc, in its order.

#include <cmath>
#include <functional>
#include <limits>
#include <vector>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "config/key_access.hpp"

namespace echoslice::daemon::config {

using nlohmann::json;

namespace {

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

template <typename T>
json optional_json(const std::optional<T>& value) {
  return value ? json(*value) : json(nullptr);
}

json vector_json(const glm::dvec3& v) { return json::array({v.x, v.y, v.z}); }

json vectors_json(const std::vector<glm::dvec3>& vs) {
  json array = json::array();
  for (const glm::dvec3& v : vs) array.push_back(vector_json(v));
  return array;
}

// A camera key's value: none while the camera is the default framing.
template <typename Of>
json camera_value(const RenderOptions& options, Of of) {
  return options.settings.camera ? of(*options.settings.camera) : json(nullptr);
}

json transfer_points(const render::TransferFunction& transfer) {
  json points = json::array();
  for (const render::TransferPoint& p : transfer.points()) {
    points.push_back({p.intensity, p.rgba.r, p.rgba.g, p.rgba.b, p.rgba.a});
  }
  return {{"reference_spacing_m", transfer.reference_spacing_m()}, {"points", points}};
}

json shadow_points(const render::ShadowTransferFunction& shadows) {
  json points = json::array();
  for (const render::ShadowPoint& p : shadows.points()) {
    points.push_back({p.shadowiness, p.colour.x, p.colour.y, p.colour.z, p.blend});
  }
  return {{"cielab", shadows.colour_space() == render::ColourSpace::Cielab}, {"points", points}};
}

}  // namespace

void set_render_width(const ConfigValue& n, const Where& w, RenderOptions& o,
                      const std::filesystem::path& /*base*/) {
  o.settings.width = positive_integer(n, w, 16384);
}
json get_render_width(const RenderOptions& o) { return o.settings.width; }

void set_render_height(const ConfigValue& n, const Where& w, RenderOptions& o,
                       const std::filesystem::path& /*base*/) {
  o.settings.height = positive_integer(n, w, 16384);
}
json get_render_height(const RenderOptions& o) { return o.settings.height; }

void set_render_planes(const ConfigValue& n, const Where& w, RenderOptions& o,
                       const std::filesystem::path& /*base*/) {
  o.settings.planes = positive_integer(n, w, 8192);
}
json get_render_planes(const RenderOptions& o) { return optional_json(o.settings.planes); }

void set_render_sample_spacing(const ConfigValue& n, const Where& w, RenderOptions& o,
                               const std::filesystem::path& /*base*/) {
  o.settings.sample_spacing_m = positive_number(n, w);
}
json get_render_sample_spacing(const RenderOptions& o) {
  return optional_json(o.settings.sample_spacing_m);
}

void set_render_skip(const ConfigValue& n, const Where& w, RenderOptions& o,
                     const std::filesystem::path& /*base*/) {
  o.settings.skip = positive_integer(n, w, 1u << 20);
}
json get_render_skip(const RenderOptions& o) { return o.settings.skip; }

void set_render_skip_tolerance(const ConfigValue& n, const Where& w, RenderOptions& o,
                               const std::filesystem::path& /*base*/) {
  o.settings.skip_tolerance_m = positive_number(n, w);
}
json get_render_skip_tolerance(const RenderOptions& o) {
  return optional_json(o.settings.skip_tolerance_m);
}

void set_render_tiles(const ConfigValue& n, const Where& w, RenderOptions& o,
                      const std::filesystem::path& /*base*/) {
  o.tile_grid = positive_integer(n, w, 64);
}
json get_render_tiles(const RenderOptions& o) { return o.tile_grid; }

void set_render_near_field(const ConfigValue& n, const Where& w, RenderOptions& o,
                           const std::filesystem::path& /*base*/) {
  using Mode = reconstruction::NearField::Mode;
  if (n.is_string() && n.text() == "auto") {
    o.near_field = {Mode::Saturated};
    return;
  }
  if (n.is_string() && n.text() == "off") {
    o.near_field = {Mode::Off};
    return;
  }
  if (n.is_string()) {
    fail(w, fmt::format("is \"{}\" (must be \"auto\", \"off\" or a depth in metres)", n.text()));
  }
  if (!n.is_number()) fail(w, "must be \"auto\", \"off\" or a depth in metres");
  const double depth = finite_number(n, w);
  if (!(depth > 0.0)) fail(w, fmt::format("{} m must be a positive depth", depth));
  o.near_field = {Mode::Depth, depth};
}
json get_render_near_field(const RenderOptions& o) {
  switch (o.near_field.mode) {
    case reconstruction::NearField::Mode::Off:
      return "off";
    case reconstruction::NearField::Mode::Saturated:
      return "auto";
    case reconstruction::NearField::Mode::Depth:
      return o.near_field.depth_m;
  }
  return nullptr;
}

void set_render_bottom(const ConfigValue& n, const Where& w, RenderOptions& o,
                       const std::filesystem::path& /*base*/) {
  const std::string mode = text(n, w, "\"auto\" or \"off\"");
  if (mode == "auto") {
    o.seabed.mode = reconstruction::Seabed::Mode::Auto;
  } else if (mode == "off") {
    o.seabed.mode = reconstruction::Seabed::Mode::Off;
  } else {
    fail(w, fmt::format("is \"{}\" (must be \"auto\" or \"off\")", mode));
  }
}
json get_render_bottom(const RenderOptions& o) {
  return o.seabed.mode == reconstruction::Seabed::Mode::Auto ? "auto" : "off";
}

void set_render_bottom_back_step_m(const ConfigValue& n, const Where& w, RenderOptions& o,
                                   const std::filesystem::path& /*base*/) {
  const double metres = finite_number(n, w);
  if (!(metres >= 0.0)) fail(w, fmt::format("{} m must be ≥ 0", metres));
  o.seabed.back_step_m = metres;
}
json get_render_bottom_back_step_m(const RenderOptions& o) { return o.seabed.back_step_m; }

void set_render_seabed_style(const ConfigValue& n, const Where& w, RenderOptions& o,
                             const std::filesystem::path& /*base*/) {
  const std::string style = text(n, w, "\"seabed\", \"echo\" or \"hidden\"");
  if (style == "seabed") {
    o.settings.seabed_style = render::SeabedStyle::Seabed;
  } else if (style == "echo") {
    o.settings.seabed_style = render::SeabedStyle::Echo;
  } else if (style == "hidden") {
    o.settings.seabed_style = render::SeabedStyle::Hidden;
  } else {
    fail(w, fmt::format("is \"{}\" (must be \"seabed\", \"echo\" or \"hidden\")", style));
  }
}
json get_render_seabed_style(const RenderOptions& o) {
  switch (o.settings.seabed_style) {
    case render::SeabedStyle::Seabed:
      return "seabed";
    case render::SeabedStyle::Echo:
      return "echo";
    case render::SeabedStyle::Hidden:
      return "hidden";
  }
  return nullptr;
}

void set_render_compositing(const ConfigValue& n, const Where& w, RenderOptions& o,
                            const std::filesystem::path& /*base*/) {
  const std::string mode = text(n, w, "\"alpha\" or \"overwrite\"");
  if (mode == "alpha") {
    o.settings.compositing = render::Compositing::AlphaBlend;
  } else if (mode == "overwrite") {
    o.settings.compositing = render::Compositing::Overwrite;
  } else {
    fail(w, fmt::format("is \"{}\" (must be \"alpha\" or \"overwrite\")", mode));
  }
}
json get_render_compositing(const RenderOptions& o) {
  return o.settings.compositing == render::Compositing::AlphaBlend ? "alpha" : "overwrite";
}

void set_render_background(const ConfigValue& n, const Where& w, RenderOptions& o,
                           const std::filesystem::path& /*base*/) {
  const glm::dvec3 c = vector3(n, w);
  for (int i = 0; i < 3; ++i) {
    if (!(c[i] >= 0.0 && c[i] <= 1.0)) fail(w, "colour components must lie in [0, 1]");
  }
  o.settings.background = c;
}
json get_render_background(const RenderOptions& o) { return vector_json(o.settings.background); }

// A preset by name (a shape over render.window), or a file of absolute intensities.
void set_render_transfer_function(const ConfigValue& n, const Where& w, RenderOptions& o,
                                  const std::filesystem::path& base) {
  const std::string name = text(n, w, "a preset (default, schools, ultrasound) or a .toml file");
  if (auto preset = render::transfer_preset(name); preset) {
    o.settings.transfer = preset.value();
    o.choices.transfer = true;
    o.choices.transfer_is_file = false;
    return;
  }
  std::filesystem::path file = name;
  if (file.extension() != ".toml") {
    fail(w, fmt::format("\"{}\" is neither a preset ({}) nor a .toml file", name,
                        fmt::join(render::kTransferPresets, ", ")));
  }
  if (file.is_relative()) file = base / file;
  auto transfer = render::TransferFunction::from_file(file);
  if (!transfer) fail(w, transfer.error().message);
  o.settings.transfer = transfer.value();
  o.choices.transfer = true;
  o.choices.transfer_is_file = true;
}
json get_render_transfer_function(const RenderOptions& o) {
  return transfer_points(o.settings.transfer);
}

void set_render_window(const ConfigValue& n, const Where& w, RenderOptions& o,
                       const std::filesystem::path& /*base*/) {
  if (n.is_string() && n.text() == "auto") {
    o.choices.window.reset();
    o.settings.window = {};
    return;
  }
  if (!n.is_array() || n.size() != 2)
    fail(w, "must be \"auto\" or [lo, hi], intensities in [0, 1]");
  const double lo = finite_number(n.at(0), w.element(0));
  const double hi = finite_number(n.at(1), w.element(1));
  if (!(lo >= 0.0 && hi <= 1.0 && lo < hi)) {
    fail(w, fmt::format("[{}, {}] must satisfy 0 ≤ lo < hi ≤ 1", lo, hi));
  }
  o.choices.window = render::IntensityWindow{lo, hi};
  o.settings.window = *o.choices.window;
}
json get_render_window(const RenderOptions& o) {
  if (!o.choices.window) return "auto";
  return json::array({o.choices.window->lo, o.choices.window->hi});
}

void set_render_colour_scale(const ConfigValue& n, const Where& w, RenderOptions& o,
                             const std::filesystem::path& /*base*/) {
  o.settings.colour_scale = boolean(n, w);
  o.choices.colour_scale = true;
}
json get_render_colour_scale(const RenderOptions& o) { return o.settings.colour_scale; }

void set_light_enabled(const ConfigValue& n, const Where& w, RenderOptions& o,
                       const std::filesystem::path& /*base*/) {
  o.settings.light.enabled = boolean(n, w);
}
json get_light_enabled(const RenderOptions& o) { return o.settings.light.enabled; }

void set_light_tilt(const ConfigValue& n, const Where& w, RenderOptions& o,
                    const std::filesystem::path& /*base*/) {
  const double tilt = finite_number(n, w);
  set_light(o, w, [&](render::Light& l) { l.tilt_deg = tilt; });
}
json get_light_tilt(const RenderOptions& o) { return o.settings.light.tilt_deg; }

void set_light_azimuth(const ConfigValue& n, const Where& w, RenderOptions& o,
                       const std::filesystem::path& /*base*/) {
  const double azimuth = finite_number(n, w);
  set_light(o, w, [&](render::Light& l) { l.azimuth_deg = azimuth; });
}
json get_light_azimuth(const RenderOptions& o) { return o.settings.light.azimuth_deg; }

void set_light_aperture(const ConfigValue& n, const Where& w, RenderOptions& o,
                        const std::filesystem::path& /*base*/) {
  const double aperture = finite_number(n, w);
  set_light(o, w, [&](render::Light& l) { l.aperture_deg = aperture; });
}
json get_light_aperture(const RenderOptions& o) { return o.settings.light.aperture_deg; }

void set_light_falloff(const ConfigValue& n, const Where& w, RenderOptions& o,
                       const std::filesystem::path& /*base*/) {
  const std::string name = text(n, w, "\"gaussian\" or \"linear\"");
  if (name == "gaussian") {
    o.settings.light.falloff = render::Falloff::Gaussian;
  } else if (name == "linear") {
    o.settings.light.falloff = render::Falloff::Linear;
  } else {
    fail(w, fmt::format("is \"{}\" (must be \"gaussian\" or \"linear\")", name));
  }
}
json get_light_falloff(const RenderOptions& o) {
  return o.settings.light.falloff == render::Falloff::Gaussian ? "gaussian" : "linear";
}

void set_shadow_transfer_function(const ConfigValue& n, const Where& w, RenderOptions& o,
                                  const std::filesystem::path& base) {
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
}
json get_shadow_transfer_function(const RenderOptions& o) {
  return shadow_points(o.settings.shadows.transfer);
}

void set_shadow_buffer_divisor(const ConfigValue& n, const Where& w, RenderOptions& o,
                               const std::filesystem::path& /*base*/) {
  o.settings.shadows.buffer_divisor = positive_integer(n, w, 16);
}
json get_shadow_buffer_divisor(const RenderOptions& o) { return o.settings.shadows.buffer_divisor; }

void set_shadow_planes_per_step(const ConfigValue& n, const Where& w, RenderOptions& o,
                                const std::filesystem::path& /*base*/) {
  o.settings.shadows.planes_per_step = positive_integer(n, w, 64);
}
json get_shadow_planes_per_step(const RenderOptions& o) {
  return optional_json(o.settings.shadows.planes_per_step);
}

void set_outline_enabled(const ConfigValue& n, const Where& w, RenderOptions& o,
                         const std::filesystem::path& /*base*/) {
  o.settings.outlines.enabled = boolean(n, w);
  o.choices.outlines = true;
}
json get_outline_enabled(const RenderOptions& o) { return o.settings.outlines.enabled; }

void set_outline_threshold(const ConfigValue& n, const Where& w, RenderOptions& o,
                           const std::filesystem::path& /*base*/) {
  if (n.is_string() && n.text() == "auto") {
    o.choices.outline_threshold.reset();
    return;
  }
  if (n.is_string())
    fail(w, fmt::format("is \"{}\" (must be \"auto\" or an intensity in [0, 1])", n.text()));
  const double t = finite_number(n, w);
  if (!(t >= 0.0 && t <= 1.0)) fail(w, "must be \"auto\" or an intensity in [0, 1]");
  o.choices.outline_threshold = t;
  o.settings.outlines.threshold = t;
}
json get_outline_threshold(const RenderOptions& o) {
  if (!o.choices.outline_threshold) return "auto";
  return *o.choices.outline_threshold;
}

void set_outline_bands(const ConfigValue& n, const Where& w, RenderOptions& o,
                       const std::filesystem::path& /*base*/) {
  const std::uint32_t bands = positive_integer(n, w, 16);
  if (!o.settings.outlines.band_colours.empty() &&
      o.settings.outlines.band_colours.size() != bands) {
    fail(w, fmt::format("is {}, but outline.colours lists {} colours", bands,
                        o.settings.outlines.band_colours.size()));
  }
  o.settings.outlines.bands = bands;
}
json get_outline_bands(const RenderOptions& o) { return o.settings.outlines.bands; }

void set_outline_band_duration_s(const ConfigValue& n, const Where& w, RenderOptions& o,
                                 const std::filesystem::path& /*base*/) {
  o.settings.outlines.band_duration_s = positive_number(n, w);
}
json get_outline_band_duration_s(const RenderOptions& o) {
  return o.settings.outlines.band_duration_s;
}

void set_outline_scale_px(const ConfigValue& n, const Where& w, RenderOptions& o,
                          const std::filesystem::path& /*base*/) {
  const double scale = positive_number(n, w);
  if (scale > 64.0) fail(w, "must be at most 64 pixels");
  o.settings.outlines.scale_px = scale;
}
json get_outline_scale_px(const RenderOptions& o) { return o.settings.outlines.scale_px; }

void set_outline_colours(const ConfigValue& n, const Where& w, RenderOptions& o,
                         const std::filesystem::path& /*base*/) {
  if (!n.is_array() || n.size() == 0 || n.size() > 16) {
    fail(w, "must be an array of 1 to 16 [r, g, b] colours, most recent band first");
  }
  std::vector<glm::dvec3> colours;
  for (std::size_t i = 0; i < n.size(); ++i) {
    const Where at = w.element(i);
    const glm::dvec3 c = vector3(n.at(i), at);
    for (int k = 0; k < 3; ++k) {
      if (!(c[k] >= 0.0 && c[k] <= 1.0)) fail(at, "colour components must lie in [0, 1]");
    }
    colours.push_back(c);
  }
  o.settings.outlines.band_colours = colours;
  o.settings.outlines.bands = static_cast<std::uint32_t>(colours.size());
}
json get_outline_colours(const RenderOptions& o) {
  return vectors_json(o.settings.outlines.band_colours);
}

void set_measures_legend(const ConfigValue& n, const Where& w, RenderOptions& o,
                         const std::filesystem::path& /*base*/) {
  o.settings.measures.legend = boolean(n, w);
}
json get_measures_legend(const RenderOptions& o) { return o.settings.measures.legend; }

void set_measures_depth_axis(const ConfigValue& n, const Where& w, RenderOptions& o,
                             const std::filesystem::path& /*base*/) {
  o.settings.measures.depth_axis = boolean(n, w);
}
json get_measures_depth_axis(const RenderOptions& o) { return o.settings.measures.depth_axis; }

void set_measures_grid(const ConfigValue& n, const Where& w, RenderOptions& o,
                       const std::filesystem::path& /*base*/) {
  o.settings.measures.grid = boolean(n, w);
}
json get_measures_grid(const RenderOptions& o) { return o.settings.measures.grid; }

void set_measures_grid_depth_m(const ConfigValue& n, const Where& w, RenderOptions& o,
                               const std::filesystem::path& /*base*/) {
  const double depth = finite_number(n, w);
  if (depth < 0.0) fail(w, "must be a depth in metres (≥ 0, below z = 0)");
  o.settings.measures.grid_depth_m = depth;
}
json get_measures_grid_depth_m(const RenderOptions& o) {
  return optional_json(o.settings.measures.grid_depth_m);
}

void set_camera_eye(const ConfigValue& n, const Where& w, RenderOptions& o,
                    const std::filesystem::path& /*base*/) {
  camera_of(o).eye = vector3(n, w);
}
json get_camera_eye(const RenderOptions& o) {
  return camera_value(o, [](const render::Camera& c) { return vector_json(c.eye); });
}

void set_camera_target(const ConfigValue& n, const Where& w, RenderOptions& o,
                       const std::filesystem::path& /*base*/) {
  camera_of(o).target = vector3(n, w);
}
json get_camera_target(const RenderOptions& o) {
  return camera_value(o, [](const render::Camera& c) { return vector_json(c.target); });
}

void set_camera_up(const ConfigValue& n, const Where& w, RenderOptions& o,
                   const std::filesystem::path& /*base*/) {
  camera_of(o).up = vector3(n, w);
}
json get_camera_up(const RenderOptions& o) {
  return camera_value(o, [](const render::Camera& c) { return vector_json(c.up); });
}

void set_camera_fov_deg(const ConfigValue& n, const Where& w, RenderOptions& o,
                        const std::filesystem::path& /*base*/) {
  const double fov = positive_number(n, w);
  if (fov >= 180.0) fail(w, "must be below 180 degrees");
  camera_of(o).vertical_fov_deg = fov;
}
json get_camera_fov_deg(const RenderOptions& o) {
  return camera_value(o, [](const render::Camera& c) { return json(c.vertical_fov_deg); });
}

void set_camera_ortho_height_m(const ConfigValue& n, const Where& w, RenderOptions& o,
                               const std::filesystem::path& /*base*/) {
  camera_of(o).ortho_height_m = positive_number(n, w);
}
json get_camera_ortho_height_m(const RenderOptions& o) {
  return camera_value(o, [](const render::Camera& c) { return optional_json(c.ortho_height_m); });
}

void set_camera_follow(const ConfigValue& n, const Where& w, RenderOptions& o,
                       const std::filesystem::path& /*base*/) {
  if (n.is_string() && n.text() == "auto") {
    o.choices.follow.reset();
    return;
  }
  if (!n.is_boolean()) fail(w, "must be \"auto\" (sonar while scans arrive), true or false");
  o.choices.follow = boolean(n, w);
}
json get_camera_follow(const RenderOptions& o) {
  return o.choices.follow ? json(*o.choices.follow) : json("auto");
}

void set_camera_follow_s(const ConfigValue& n, const Where& w, RenderOptions& o,
                         const std::filesystem::path& /*base*/) {
  o.choices.follow_s = positive_number(n, w);
}
json get_camera_follow_s(const RenderOptions& o) { return o.choices.follow_s; }

void set_store_capacity(const ConfigValue& n, const Where& w, RenderOptions& o,
                        const std::filesystem::path& /*base*/) {
  o.capacity = positive_integer(n, w, 1u << 16);
}
json get_store_capacity(const RenderOptions& o) { return optional_json(o.capacity); }

void set_store_time_to_live_s(const ConfigValue& n, const Where& w, RenderOptions& o,
                              const std::filesystem::path& /*base*/) {
  o.time_to_live_s = positive_number(n, w);
}
json get_store_time_to_live_s(const RenderOptions& o) { return optional_json(o.time_to_live_s); }

void set_scan_max_width(const ConfigValue& n, const Where& w, RenderOptions& o,
                        const std::filesystem::path& /*base*/) {
  o.limits.max_width = positive_integer(n, w, 1u << 20);
}
json get_scan_max_width(const RenderOptions& o) { return o.limits.max_width; }

void set_scan_max_height(const ConfigValue& n, const Where& w, RenderOptions& o,
                         const std::filesystem::path& /*base*/) {
  o.limits.max_height = positive_integer(n, w, 1u << 20);
}
json get_scan_max_height(const RenderOptions& o) { return o.limits.max_height; }

void set_scan_orthonormal_tolerance(const ConfigValue& n, const Where& w, RenderOptions& o,
                                    const std::filesystem::path& /*base*/) {
  o.limits.orthonormal_tolerance = positive_number(n, w);
}
json get_scan_orthonormal_tolerance(const RenderOptions& o) {
  return o.limits.orthonormal_tolerance;
}

std::optional<std::size_t> render_key_index(std::string_view name) {
  for (std::size_t i = 0; i < kRenderKeys.size(); ++i) {
    if (kRenderKeys[i].name == name) return i;
  }
  return std::nullopt;
}

}  // namespace echoslice::daemon::config
