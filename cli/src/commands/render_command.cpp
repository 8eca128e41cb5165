#include "commands/render_command.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>
#include <memory>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <CLI/CLI.hpp>

#include "command.hpp"
#include "echoslice/daemon/config/config_keys.hpp"
#include "echoslice/daemon/config/render_config.hpp"
#include "echoslice/io/recordings/recording.hpp"
#include "echoslice/render/core/measures.hpp"
#include "echoslice/render/core/view_defaults.hpp"
#include "echoslice/render/headless_context.hpp"
#include "echoslice/render/volume_renderer.hpp"
#include "progress.hpp"
#include "shared_flags.hpp"

namespace echoslice::cli {

namespace {

// ", the sea bottom on 97 % of beams (found)" / "(the sounder's)"; nothing without a seabed.
std::string bottom_summary(const reconstruction::ScanStore& store) {
  std::size_t beams = 0, with_bottom = 0, sounders = 0, scans = 0;
  for (const std::uint32_t layer : store.live_layers()) {
    const reconstruction::StoredScan& scan = store.layer(layer);
    if (scan.bottom_rows.empty()) continue;
    ++scans;
    sounders += scan.bottom_from_sounder;
    beams += scan.bottom_rows.size();
    for (const float row : scan.bottom_rows) with_bottom += !std::isnan(row);
  }
  if (scans == 0) return {};
  return fmt::format(", the sea bottom on {:.0f} % of beams ({})",
                     100.0 * static_cast<double>(with_bottom) / static_cast<double>(beams),
                     sounders == scans ? "the sounder's"
                     : sounders == 0   ? "found"
                                       : "the sounder's and found");
}

}  // namespace

int run_render_command(const RenderCommandOptions& options) {
  if (options.render.settings.camera && (std::isnan(options.render.settings.camera->eye.x) ||
                                         std::isnan(options.render.settings.camera->target.x))) {
    fmt::print(stderr,
               "echoslice render: camera.eye and camera.target go together (set both, "
               "or neither for the default view)\n");
    return 1;
  }
  io::RecordingOptions recording_options = options.recording;
  recording_options.limits = options.render.limits;
  auto recording = io::open_recording(options.input, recording_options);
  if (!recording) {
    fmt::print(stderr, "echoslice render: {}\n", recording.error().message);
    return 2;
  }
  const auto entries = static_cast<std::uint32_t>(recording->scan_count());
  if (options.frames_every) {
    std::error_code ec;
    std::filesystem::create_directories(options.output, ec);
    if (ec) {
      fmt::print(stderr, "echoslice render: {}: cannot create directory: {}\n",
                 options.output.string(), ec.message());
      return 1;
    }
  }
  try {
    auto context = render::HeadlessContext::create();
    // By default the store holds the whole survey, as far as this GL's textures reach.
    std::uint32_t capacity = options.render.capacity.value_or(std::max(entries, 2u));
    if (!options.render.capacity && capacity > render::VolumeRenderer::largest_capacity()) {
      capacity = render::VolumeRenderer::largest_capacity();
      fmt::print(stderr,
                 "echoslice render: the store holds the newest {} of {} scans (this OpenGL's "
                 "largest 3D texture); set --capacity to choose\n",
                 capacity, entries);
    }
    render::VolumeRenderer renderer(capacity, options.render.time_to_live_s,
                                    options.render.tile_grid, options.render.near_field,
                                    options.render.seabed);
    std::uint32_t refused = 0;
    Progress progress(fmt::format("render {}", options.input.string()), entries);
    std::uint32_t accepted = 0;
    std::uint32_t frames = 0;
    bool failed = false;
    // What the options leave open is decided from the scans stored so far.
    std::optional<render::IntensityWindow> window_in_force;
    const auto frame_defaults = [&] {
      render::RenderSettings settings = options.render.settings;
      render::apply_data_defaults(options.render.choices, 0.0, renderer.store(), window_in_force,
                                  settings);
      return settings;
    };
    // Fish schools, labelled on frames with outlines (docs/rendering.md, "Schools").
    std::optional<reconstruction::SchoolDetector> schools;
    const auto detect = [&](const io::Scan& scan, const reconstruction::StoredScan& stored) {
      if (scan.metadata.modality != io::Modality::Sonar && stored.seabed_rows.empty()) return;
      if (!schools) schools.emplace();
      schools->set_threshold(options.render.choices.outline_threshold.value_or(
          render::auto_outline_threshold(scan.metadata)));
      schools->add(scan, stored.valid, stored.seabed_rows);
    };
    const auto frame_settings = [&] {
      render::RenderSettings settings = frame_defaults();
      if (schools && settings.outlines.enabled) {
        for (const reconstruction::School& school : schools->schools()) {
          if (school.volume_m3 > 0.0)
            settings.measures.school_labels.push_back(render::school_label(school));
        }
      }
      return settings;
    };
    const io::SurveyReadReport report = recording->read(
        [&](io::Scan&& scan) {
          if (io::Status inserted = renderer.insert(scan, detect); !inserted) {
            fmt::print(stderr, "echoslice render: skipped {}\n", inserted.error().message);
            ++refused;
            return;
          }
          ++accepted;
          if (options.frames_every && !failed && accepted % *options.frames_every == 0) {
            const auto file = options.output / fmt::format("frame_{:06}.png", frames++);
            if (io::Status written = io::write_image(file, renderer.render(frame_settings()));
                !written) {
              fmt::print(stderr, "echoslice render: {}\n", written.error().message);
              failed = true;
            }
          }
        },
        [&](std::size_t done) { progress.update(done); });
    progress.finish();
    for (const std::string& problem : report.problems) {
      fmt::print(stderr, "echoslice render: skipped {}\n", problem);
    }
    if (failed) return 1;
    if (accepted == 0) {
      fmt::print(stderr, "echoslice render: {}: no valid scans to render\n",
                 options.input.string());
      return 1;
    }
    const render::RenderSettings last_settings = frame_settings();
    if (!options.frames_every) {
      const io::RgbaImage image = renderer.render(last_settings);
      if (io::Status written = io::write_image(options.output, image); !written) {
        fmt::print(stderr, "echoslice render: {}\n", written.error().message);
        return 1;
      }
    }
    const render::FrameStats& stats = renderer.last_frame();
    // Ultrasound planes are a fraction of a millimetre apart, sonar planes decimetres.
    const std::string spacing = stats.plane_spacing_m < 0.01
                                    ? fmt::format("{:.3g} mm", 1e3 * stats.plane_spacing_m)
                                    : fmt::format("{:.3g} m", stats.plane_spacing_m);
    const std::string shading =
        stats.shadow_steps > 0
            ? fmt::format("shaded in {} steps on a {}×{} occlusion grid", stats.shadow_steps,
                          stats.shadow_grid_width, stats.shadow_grid_height)
            : std::string("unshaded");
    // What the data decided: the modality, the window and the scale's units.
    const io::ScanMetadata metadata = render::live_metadata(renderer.store());
    const reconstruction::NearFieldCut& near_field = renderer.store().near_field();
    const std::string defaults = fmt::format(
        "{}, window {:.2f}–{:.2f}{}{}{}{}", io::to_string(metadata.modality),
        last_settings.window.lo, last_settings.window.hi,
        options.render.choices.window ? "" : " (auto)",
        near_field.rows_in_force() > 0
            ? fmt::format(", the first {} of each scan left out (near field)",
                          near_field.depth_in_force_m() < 1.0
                              ? fmt::format("{:.1f} mm", 1e3 * near_field.depth_in_force_m())
                              : fmt::format("{:.1f} m", near_field.depth_in_force_m()))
            : std::string(),
        bottom_summary(renderer.store()),
        last_settings.colour_scale
            ? fmt::format(", colour scale in {}", render::colour_scale_units(metadata.db))
            : std::string());
    fmt::print(
        "rendered {} scans ({} skipped) on {}: {} planes {} apart, {} hexahedra "
        "({} prisms, {} culled as transparent), {}; {} → {}\n",
        accepted, report.skipped, context->renderer(), stats.planes, spacing, stats.hexahedra,
        stats.prisms, stats.transparent_hexahedra, shading, defaults,
        options.frames_every ? fmt::format("{} frames in {}", frames, options.output.string())
                             : options.output.string());
    return 0;
  } catch (const std::exception& error) {
    fmt::print(stderr, "echoslice render: {}\n", error.what());
    return 1;
  }
}

namespace {

// What the flags say, before --config and --set are applied beneath them.
struct RenderFlags {
  RenderCommandOptions given;
  RecordingFlags recording;
  std::string config;
  std::vector<std::string> sets;
  std::vector<double> eye, target, up;
  std::optional<double> fov_deg, ortho_m;
  std::string compositing = "alpha";
  std::string transfer_file;
  std::string window;
  std::string near_field;
  std::vector<double> background;
};

// Defaults, then --config, then --set, then the flags given explicitly.
int run_render_flags(const RenderFlags& flags, const CLI::App& command) {
  RenderCommandOptions options;
  options.input = flags.given.input;
  options.output = flags.given.output;
  options.frames_every = flags.given.frames_every;
  if (!apply_recording_flags(flags.recording, options.recording, "render")) return 2;
  daemon::RenderOptions& render = options.render;
  if (!flags.config.empty()) daemon::apply_render_config_file(flags.config, render);
  for (const std::string& assignment : flags.sets)
    daemon::apply_render_override(assignment, render);
  auto given = [&](const char* name) { return command.count(name) > 0; };
  const daemon::RenderOptions& cli = flags.given.render;
  render::RenderSettings& settings = render.settings;
  if (given("--width")) settings.width = cli.settings.width;
  if (given("--height")) settings.height = cli.settings.height;
  if (given("--planes")) settings.planes = cli.settings.planes;
  if (given("--spacing")) settings.sample_spacing_m = cli.settings.sample_spacing_m;
  if (given("--skip")) settings.skip = cli.settings.skip;
  if (given("--skip-tolerance")) settings.skip_tolerance_m = cli.settings.skip_tolerance_m;
  if (given("--tiles")) render.tile_grid = cli.tile_grid;
  if (given("--capacity")) render.capacity = cli.capacity;
  if (given("--ttl")) render.time_to_live_s = cli.time_to_live_s;
  const std::vector<double>& eye = flags.eye;
  const std::vector<double>& target = flags.target;
  const std::vector<double>& up = flags.up;
  if (!eye.empty() || !target.empty()) {
    if (eye.empty() || target.empty()) {
      fmt::print(stderr, "echoslice render: --eye and --target go together\n");
      return 1;
    }
    render::Camera camera;
    camera.eye = {eye[0], eye[1], eye[2]};
    camera.target = {target[0], target[1], target[2]};
    if (!up.empty()) camera.up = {up[0], up[1], up[2]};
    if (flags.fov_deg) camera.vertical_fov_deg = *flags.fov_deg;
    camera.ortho_height_m = flags.ortho_m;
    settings.camera = camera;
  } else if (flags.fov_deg || flags.ortho_m || !up.empty()) {
    if (!settings.camera) {
      fmt::print(stderr,
                 "echoslice render: --fov, --ortho and --up need --eye and --target (or "
                 "camera.eye and camera.target in the configuration)\n");
      return 1;
    }
    if (!up.empty()) settings.camera->up = {up[0], up[1], up[2]};
    if (flags.fov_deg) settings.camera->vertical_fov_deg = *flags.fov_deg;
    if (flags.ortho_m) settings.camera->ortho_height_m = flags.ortho_m;
  }
  if (given("--compositing")) {
    settings.compositing = flags.compositing == "overwrite" ? render::Compositing::Overwrite
                                                            : render::Compositing::AlphaBlend;
  }
  if (!flags.background.empty()) {
    settings.background = {flags.background[0], flags.background[1], flags.background[2]};
  }
  if (!flags.window.empty()) {
    const std::string value = flags.window == "auto" ? "\"auto\"" : "[" + flags.window + "]";
    try {
      daemon::apply_render_override(std::string(daemon::keys::render_window) + "=" + value, render);
    } catch (const std::exception& error) {
      fmt::print(stderr, "echoslice render: --window: {}\n", error.what());
      return 1;
    }
  }
  if (!flags.near_field.empty()) {
    const bool word = flags.near_field == "auto" || flags.near_field == "off";
    const std::string value = word ? "\"" + flags.near_field + "\"" : flags.near_field;
    try {
      daemon::apply_render_override(std::string(daemon::keys::render_near_field) + "=" + value,
                                    render);
    } catch (const std::exception& error) {
      fmt::print(stderr, "echoslice render: --near-field: {}\n", error.what());
      return 1;
    }
  }
  if (!flags.transfer_file.empty()) {
    // A preset by name, else a file (as render.transfer_function reads it).
    try {
      daemon::apply_render_override(
          std::string(daemon::keys::render_transfer_function) + "=\"" + flags.transfer_file + "\"",
          render);
    } catch (const std::exception& error) {
      fmt::print(stderr, "echoslice render: --transfer: {}\n", error.what());
      return 1;
    }
  }
  return run_render_command(options);
}

}  // namespace

void add_render_command(CLI::App& app, Commands& commands) {
  auto flags = std::make_shared<RenderFlags>();
  RenderCommandOptions& given = flags->given;
  render::RenderSettings& settings = given.render.settings;
  auto* command = app.add_subcommand(
      "render",
      "Render a survey as an illuminated volume straight from its scans (no voxel grid), as "
      "it looks after its last scan, or one frame per arriving scan (--frames).");
  command->add_option("INPUT", given.input, kInputHelp)->required();
  add_recording_flags(*command, flags->recording);
  command
      ->add_option("-o,--output", given.output,
                   "Image file (.png, .tif, .exr, .jpg); a directory with --frames")
      ->required();
  command
      ->add_option("--frames", given.frames_every,
                   "Write a frame after every N-th scan into the output directory")
      ->check(CLI::PositiveNumber);
  command->add_option("--width", settings.width, "Image width in pixels")
      ->check(CLI::Range(1u, 16384u))
      ->capture_default_str();
  command->add_option("--height", settings.height, "Image height in pixels")
      ->check(CLI::Range(1u, 16384u))
      ->capture_default_str();
  command->add_option("--eye", flags->eye, "Camera position x,y,z in world metres")
      ->expected(3)
      ->delimiter(',');
  command->add_option("--target", flags->target, "Point looked at, x,y,z")
      ->expected(3)
      ->delimiter(',');
  command->add_option("--up", flags->up, "Up direction x,y,z (default 0,0,1)")
      ->expected(3)
      ->delimiter(',');
  auto* fov = command->add_option("--fov", flags->fov_deg,
                                  "Vertical field of view in degrees "
                                  "(perspective, default 35)");
  command->add_option("--ortho", flags->ortho_m, "Orthographic view of this height in metres")
      ->excludes(fov);
  command
      ->add_option("--planes", settings.planes,
                   "Number of view-aligned planes across the volume's depth")
      ->check(CLI::PositiveNumber);
  command
      ->add_option("--spacing", settings.sample_spacing_m,
                   "Distance between planes in metres (default: the data's resolution)")
      ->check(CLI::PositiveNumber);
  command
      ->add_option("--skip-tolerance", settings.skip_tolerance_m,
                   "Error-bounded skipping: pairs span as many scans (up to --skip, default 32) "
                   "as keep each skipped scan within this many metres of its interpolation")
      ->check(CLI::PositiveNumber);
  command->add_option("--skip", settings.skip, "Scan skipping k")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  command
      ->add_option("--compositing", flags->compositing,
                   "alpha (newer over older) | overwrite (newest wins) where polygons of "
                   "one plane overlap")
      ->check(CLI::IsMember({"alpha", "overwrite"}))
      ->capture_default_str();
  command->add_option("--transfer", flags->transfer_file,
                      "Transfer function: a preset (default, schools, ultrasound), laid over "
                      "--window, or a file of absolute intensities (docs/rendering.md). "
                      "Default: the data's modality's preset");
  command->add_option("--window", flags->window,
                      "Intensities the transfer function's preset spans: auto (fitted to the "
                      "data's histogram, the default) or LO,HI in [0, 1]");
  command->add_option("--near-field", flags->near_field,
                      "Rows next to the transducer left out of each scan: auto (an ultrasound "
                      "sweep's saturated band, the default), off, or a depth in metres "
                      "(docs/rendering.md, \"Near field\")");
  command->add_option("--background", flags->background, "Background colour r,g,b in [0, 1]")
      ->expected(3)
      ->delimiter(',');
  command
      ->add_option("--capacity", given.render.capacity,
                   "Scans the store holds (default: all of the survey)")
      ->check(CLI::PositiveNumber);
  command
      ->add_option("--tiles", given.render.tile_grid,
                   "Cut each scan into N × N tiles; tiles the transfer function makes "
                   "transparent are not drawn")
      ->check(CLI::Range(1u, 64u))
      ->capture_default_str();
  command
      ->add_option("--config", flags->config,
                   "Configuration file (config/echoslice.toml documents the keys)")
      ->check(CLI::ExistingFile);
  command->add_option("--set", flags->sets,
                      "Override one configuration key: section.key=value (repeatable); "
                      "flags given on the command line win over both");
  command
      ->add_option("--ttl", given.render.time_to_live_s,
                   "Time-to-live in seconds behind the newest scan")
      ->check(CLI::PositiveNumber);
  commands.push_back({command, [flags, command] { return run_render_flags(*flags, *command); }});
}

}  // namespace echoslice::cli
