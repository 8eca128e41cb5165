#include "echoslice/daemon/bench_command.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <stdexcept>
#include <thread>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "echoslice/io/synthetic_survey.hpp"
#include "echoslice/render/headless_context.hpp"
#include "echoslice/render/volume_renderer.hpp"

namespace echoslice::daemon {

namespace {

template <class F>
double median_ms(std::uint32_t repeats, F&& frame) {
  frame();  // warm-up: first-use costs (shader specialisation, allocation) are not frames
  std::vector<double> times;
  for (std::uint32_t i = 0; i < repeats; ++i) {
    const auto start = std::chrono::steady_clock::now();
    frame();
    times.push_back(
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
            .count());
  }
  std::sort(times.begin(), times.end());
  return times[times.size() / 2];
}

std::uint64_t covered_pixels(const io::RgbaImage& image) {
  std::uint64_t covered = 0;
  for (std::size_t i = 0; i < image.pixels.size(); i += 4) {
    covered += (image.pixels[i] | image.pixels[i + 1] | image.pixels[i + 2]) != 0 ? 1 : 0;
  }
  return covered;
}

}  // namespace

int run_bench_render(const BenchRenderOptions& options) {
  try {
    auto context = render::HeadlessContext::create();
    io::SyntheticOptions synthetic;
    synthetic.kind = io::SyntheticKind::Sonar;
    synthetic.pings = options.scans;
    synthetic.width = options.width;
    synthetic.height = options.height;
    synthetic.seed = 1;
    synthetic.stabilised = options.stabilised;
    const io::SyntheticSurvey survey(synthetic);
    render::VolumeRenderer renderer(options.scans, std::nullopt, options.tile_grid);
    fmt::print(stderr, "bench render: synthesising {} scans of {} × {} ...\n", options.scans,
               options.width, options.height);
    std::vector<double> insert_ms;
    for (std::uint32_t i = 0; i < survey.size(); ++i) {
      const io::Scan scan = survey.scan(i);
      const auto start = std::chrono::steady_clock::now();
      if (io::Status inserted = renderer.insert(scan); !inserted) {
        throw std::runtime_error(inserted.error().message);
      }
      insert_ms.push_back(
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
              .count());
    }
    std::sort(insert_ms.begin(), insert_ms.end());

    nlohmann::json report;
    report["renderer"] = context->renderer();
    report["gl_version"] = context->version();
    report["hardware_threads"] = std::thread::hardware_concurrency();
    report["workload"] = {{"scans", options.scans},
                          {"scan_width", options.width},
                          {"scan_height", options.height},
                          {"viewport", {options.viewport_width, options.viewport_height}},
                          {"repeats", options.repeats},
                          {"tile_grid", options.tile_grid},
                          {"stabilised", options.stabilised}};
    report["insert_ms_median"] = insert_ms[insert_ms.size() / 2];
    report["cases"] = nlohmann::json::array();

    fmt::print("echoslice bench render — {} scans of {}×{} u8, {}×{} viewport, {}\n", options.scans,
               options.width, options.height, options.viewport_width, options.viewport_height,
               context->renderer());
    fmt::print("{:>7} {:>5} {:>10} {:>10} {:>10} {:>10} {:>12} {:>10}\n", "planes", "skip",
               "hexahedra", "GS runs", "frame ms", "floor ms", "frame/floor", "covered px");
    struct Case {
      std::uint32_t planes;
      std::uint32_t skip;
      std::optional<double> tolerance;
    };
    std::vector<Case> cases;
    for (std::uint32_t planes : {518u, 259u}) {
      for (std::uint32_t skip : {1u, 6u}) cases.push_back({planes, skip, std::nullopt});
      if (options.skip_tolerance_m) cases.push_back({planes, 1u, options.skip_tolerance_m});
    }
    for (const Case& c : cases) {
      {
        const std::uint32_t planes = c.planes;
        const std::uint32_t skip = c.skip;
        render::RenderSettings settings;
        settings.width = options.viewport_width;
        settings.height = options.viewport_height;
        settings.planes = planes;
        settings.skip = skip;
        settings.skip_tolerance_m = c.tolerance;
        io::RgbaImage frame;
        const double frame_ms =
            median_ms(options.repeats, [&] { frame = renderer.render(settings); });
        const render::FrameStats stats = renderer.last_frame();
        const std::uint64_t covered = covered_pixels(frame);
        const double floor_ms =
            median_ms(options.repeats, [&] { (void)renderer.render_floor(settings, covered); });
        const std::string skip_label =
            c.tolerance ? fmt::format("≤{}m", *c.tolerance) : fmt::format("{}", skip);
        fmt::print("{:>7} {:>5} {:>10} {:>10} {:>10.1f} {:>10.1f} {:>12.2f} {:>10}\n", stats.planes,
                   skip_label, stats.hexahedra, stats.plane_hexahedron_pairs, frame_ms, floor_ms,
                   frame_ms / floor_ms, covered);
        report["cases"].push_back(
            {{"planes", stats.planes},
             {"skip", skip},
             {"skip_tolerance_m", c.tolerance ? nlohmann::json(*c.tolerance) : nlohmann::json()},
             {"hexahedra", stats.hexahedra},
             {"geometry_shader_invocations", stats.plane_hexahedron_pairs},
             {"frame_ms_median", frame_ms},
             {"floor_ms_median", floor_ms},
             {"frame_over_floor", frame_ms / floor_ms},
             {"covered_pixels", covered}});
      }
    }
    fmt::print("scan insert (one layer upload): median {:.2f} ms\n",
               insert_ms[insert_ms.size() / 2]);
    if (options.json) {
      std::ofstream out(*options.json);
      out << report.dump(2) << "\n";
      if (!out) {
        fmt::print(stderr, "echoslice bench: {}: cannot write the report\n",
                   options.json->string());
        return 1;
      }
    } else {
      fmt::print("{}\n", report.dump());
    }
    return 0;
  } catch (const std::exception& error) {
    fmt::print(stderr, "echoslice bench: {}\n", error.what());
    return 1;
  }
}

}  // namespace echoslice::daemon
