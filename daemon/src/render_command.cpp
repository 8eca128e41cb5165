#include "echoslice/daemon/render_command.hpp"

#include <cmath>
#include <cstdio>
#include <exception>

#include <fmt/format.h>

#include "echoslice/daemon/progress.hpp"
#include "echoslice/io/recording.hpp"
#include "echoslice/render/headless_context.hpp"
#include "echoslice/render/volume_renderer.hpp"

namespace echoslice::daemon {

int run_render_command(const RenderCommandOptions& options) {
  if (options.settings.camera && (std::isnan(options.settings.camera->eye.x) ||
                                  std::isnan(options.settings.camera->target.x))) {
    fmt::print(stderr,
               "echoslice render: camera.eye and camera.target go together (set both, "
               "or neither for the default view)\n");
    return 1;
  }
  io::RecordingOptions recording_options = options.recording;
  recording_options.limits = options.limits;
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
    std::uint32_t capacity = options.capacity.value_or(std::max(entries, 2u));
    if (!options.capacity && capacity > render::VolumeRenderer::largest_capacity()) {
      capacity = render::VolumeRenderer::largest_capacity();
      fmt::print(stderr,
                 "echoslice render: the store holds the newest {} of {} scans (this OpenGL's "
                 "largest 3D texture); set --capacity to choose\n",
                 capacity, entries);
    }
    render::VolumeRenderer renderer(capacity, options.time_to_live_s, options.tile_grid);
    std::uint32_t refused = 0;
    Progress progress(fmt::format("render {}", options.input.string()), entries);
    std::uint32_t accepted = 0;
    std::uint32_t frames = 0;
    bool failed = false;
    const io::SurveyReadReport report = recording->read(
        [&](io::Scan&& scan) {
          if (io::Status inserted = renderer.insert(scan); !inserted) {
            fmt::print(stderr, "echoslice render: skipped {}\n", inserted.error().message);
            ++refused;
            return;
          }
          ++accepted;
          if (options.frames_every && !failed && accepted % *options.frames_every == 0) {
            const auto file = options.output / fmt::format("frame_{:06}.png", frames++);
            if (io::Status written = io::write_image(file, renderer.render(options.settings));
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
    if (!options.frames_every) {
      const io::RgbaImage image = renderer.render(options.settings);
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
    fmt::print(
        "rendered {} scans ({} skipped) on {}: {} planes {} apart, {} hexahedra "
        "({} prisms, {} culled as transparent), {} → {}\n",
        accepted, report.skipped, context->renderer(), stats.planes, spacing, stats.hexahedra,
        stats.prisms, stats.transparent_hexahedra, shading,
        options.frames_every ? fmt::format("{} frames in {}", frames, options.output.string())
                             : options.output.string());
    return 0;
  } catch (const std::exception& error) {
    fmt::print(stderr, "echoslice render: {}\n", error.what());
    return 1;
  }
}

}  // namespace echoslice::daemon
