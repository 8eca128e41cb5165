#include "bench/render_bench.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <stdexcept>
#include <thread>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "echoslice/io/synthetic/synthetic_survey.hpp"
#include "echoslice/render/headless_context.hpp"
#include "echoslice/render/volume_renderer.hpp"

namespace echoslice::cli {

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
        settings.light.enabled = false;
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

    // Shading (issue 4's goal: at most 2 × the unshaded frame), measured side by side.
    fmt::print("\nshadows (default light and shadow colours)\n");
    fmt::print("{:>7} {:>5} {:>8} {:>6} {:>12} {:>12} {:>16}\n", "planes", "skip", "divisor",
               "steps", "unshaded ms", "shadowed ms", "shadowed/unshaded");
    report["shadow_cases"] = nlohmann::json::array();
    for (std::uint32_t planes : {518u, 259u}) {
      for (std::uint32_t skip : {1u, 6u}) {
        render::RenderSettings unshaded;
        unshaded.width = options.viewport_width;
        unshaded.height = options.viewport_height;
        unshaded.planes = planes;
        unshaded.skip = skip;
        unshaded.light.enabled = false;
        render::RenderSettings shadowed = unshaded;
        shadowed.light.enabled = true;
        const double unshaded_ms =
            median_ms(options.repeats, [&] { (void)renderer.render(unshaded); });
        const double shadowed_ms =
            median_ms(options.repeats, [&] { (void)renderer.render(shadowed); });
        const render::FrameStats stats = renderer.last_frame();
        fmt::print("{:>7} {:>5} {:>8} {:>6} {:>12.1f} {:>12.1f} {:>16.2f}\n", stats.planes, skip,
                   shadowed.shadows.buffer_divisor, stats.shadow_steps, unshaded_ms, shadowed_ms,
                   shadowed_ms / unshaded_ms);
        report["shadow_cases"].push_back({{"planes", stats.planes},
                                          {"skip", skip},
                                          {"buffer_divisor", shadowed.shadows.buffer_divisor},
                                          {"shadow_steps", stats.shadow_steps},
                                          {"planes_per_step", stats.planes_per_step},
                                          {"unshaded_ms_median", unshaded_ms},
                                          {"shadowed_ms_median", shadowed_ms},
                                          {"shadowed_over_unshaded", shadowed_ms / unshaded_ms}});
      }
    }
    // Temporal outlines: image-space passes after the slices (Paper D calls their cost
    // negligible beside the volume's).
    {
      render::RenderSettings plain;
      plain.width = options.viewport_width;
      plain.height = options.viewport_height;
      plain.planes = 518;
      plain.light.enabled = false;
      render::RenderSettings outlined = plain;
      outlined.outlines.enabled = true;
      const double plain_ms = median_ms(options.repeats, [&] { (void)renderer.render(plain); });
      const double outlined_ms =
          median_ms(options.repeats, [&] { (void)renderer.render(outlined); });
      fmt::print(
          "\noutlines (518 planes, k = 1, unshaded): {:.1f} ms against {:.1f} ms without "
          "({:+.1f} ms, {:.2f} ×)\n",
          outlined_ms, plain_ms, outlined_ms - plain_ms, outlined_ms / plain_ms);
      report["outlines"] = {{"plain_ms_median", plain_ms},
                            {"outlined_ms_median", outlined_ms},
                            {"outlined_over_plain", outlined_ms / plain_ms}};
    }
    // The reduced occlusion buffer's error: against the full-resolution buffer updated at
    // every plane (Paper A's own scheme), same workload (518 planes, k = 1).
    if (options.shadow_error) {
      render::RenderSettings exact;
      exact.width = options.viewport_width;
      exact.height = options.viewport_height;
      exact.planes = 518;
      exact.shadows.buffer_divisor = 1;
      exact.shadows.planes_per_step = 1;
      const io::RgbaImage reference = renderer.render(exact);
      fmt::print(
          "error against the full-resolution buffer updated at every plane ({} steps), "
          "8-bit units over the covered pixels:\n",
          renderer.last_frame().shadow_steps);
      report["shadow_error"] = nlohmann::json::array();
      struct Reduced {
        std::uint32_t divisor;
        std::optional<std::uint32_t> per_step;
      };
      std::vector<Reduced> reductions;
      for (std::uint32_t divisor : {1u, 2u, 4u}) {
        for (std::uint32_t per_step : {1u, 2u, 4u, 8u}) {
          if (divisor > 1 || per_step > 1) reductions.push_back({divisor, per_step});
        }
        reductions.push_back({divisor, std::nullopt});
      }
      for (const Reduced& r : reductions) {
        const std::uint32_t divisor = r.divisor;
        render::RenderSettings reduced = exact;
        reduced.shadows.buffer_divisor = divisor;
        reduced.shadows.planes_per_step = r.per_step;
        io::RgbaImage image;
        const double reduced_ms =
            median_ms(std::min(options.repeats, 3u), [&] { image = renderer.render(reduced); });
        const render::FrameStats stats = renderer.last_frame();
        int max_error = 0;
        double sum = 0.0;
        std::uint64_t count = 0, above = 0;
        for (std::size_t i = 0; i < image.pixels.size(); i += 4) {
          const bool covered =
              (reference.pixels[i] | reference.pixels[i + 1] | reference.pixels[i + 2]) != 0;
          if (!covered) continue;
          int pixel_error = 0;
          for (int c = 0; c < 3; ++c) {
            pixel_error = std::max(
                pixel_error, std::abs(int{image.pixels[i + c]} - int{reference.pixels[i + c]}));
          }
          max_error = std::max(max_error, pixel_error);
          sum += pixel_error;
          above += pixel_error > 8 ? 1 : 0;
          ++count;
        }
        const double mean = count ? sum / static_cast<double>(count) : 0.0;
        const double fraction =
            count ? static_cast<double>(above) / static_cast<double>(count) : 0.0;
        fmt::print(
            "  divisor {} {:>2} planes per step{}: max {:>3}, mean {:5.2f}, {:5.2f} % above 8; "
            "{:.1f} ms, grid {}×{}\n",
            divisor, stats.planes_per_step, r.per_step ? "       " : " (auto)", max_error, mean,
            100.0 * fraction, reduced_ms, stats.shadow_grid_width, stats.shadow_grid_height);
        report["shadow_error"].push_back({{"buffer_divisor", divisor},
                                          {"planes_per_step", stats.planes_per_step},
                                          {"max", max_error},
                                          {"mean", mean},
                                          {"frame_ms_median", reduced_ms},
                                          {"fraction_above_8", fraction}});
      }
    }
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

}  // namespace echoslice::cli
