#include "bench/filter_bench.hpp"

#include <chrono>
#include <cstdio>
#include <fstream>
#include <functional>
#include <string>
#include <thread>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "echoslice/filter/comparison_filters.hpp"
#include "echoslice/filter/reference_filter.hpp"
#include "echoslice/filter/speckle_phantom.hpp"
#include "echoslice/io/synthetic/synthetic_survey.hpp"

namespace echoslice::cli {

namespace {

// Scans per second over all of `scans` (after one warm-up scan).
double scans_per_second(const std::vector<io::Scan>& scans, std::uint32_t count,
                        const std::function<io::Scan(const io::Scan&)>& run) {
  volatile std::uint8_t sink = run(scans.front()).pixels.front();
  const auto start = std::chrono::steady_clock::now();
  for (std::uint32_t i = 0; i < count; ++i) {
    sink = static_cast<std::uint8_t>(sink + run(scans[i % scans.size()]).pixels.front());
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return count / seconds;
}

}  // namespace

int run_bench_filter(const BenchFilterOptions& options) {
  try {
    if (io::Status usable = filter::validate(options.params); !usable) {
      fmt::print(stderr, "echoslice bench filter: {}\n", usable.error().message);
      return 1;
    }
    io::SyntheticOptions synthetic;
    synthetic.kind = io::SyntheticKind::Ultrasound;
    synthetic.pings = std::min(options.scans, 16u);
    synthetic.width = options.width;
    synthetic.height = options.height;
    const io::SyntheticSurvey survey(synthetic);
    std::vector<io::Scan> scans;
    for (std::uint32_t i = 0; i < survey.size(); ++i) scans.push_back(survey.scan(i));

    const std::uint32_t threads = options.params.threads
                                      ? options.params.threads
                                      : std::max(1u, std::thread::hardware_concurrency());
    filter::StreamlineFilterParams parallel = options.params;
    parallel.threads = threads;
    filter::StreamlineFilterParams single = options.params;
    single.threads = 1;
    const filter::StreamlineFilter fast(parallel);
    const filter::StreamlineFilter fast_single(single);

    fmt::print(stderr, "bench filter: {} + {} scans of {} × {} ...\n", options.scans,
               options.plain_scans, options.width, options.height);
    const double fast_rate =
        scans_per_second(scans, options.scans, [&](const io::Scan& s) { return fast.apply(s); });
    const double single_rate = scans_per_second(
        scans, options.scans, [&](const io::Scan& s) { return fast_single.apply(s); });
    const double plain_rate = scans_per_second(scans, options.plain_scans, [&](const io::Scan& s) {
      io::Scan out = s;
      const io::PixelRect rect = s.valid_rect();
      filter::store_intensities(
          filter::reference_streamline_filter(filter::intensities(s, rect), options.params), rect,
          out);
      return out;
    });

    const filter::StreamlineFilterParams& p = options.params;
    fmt::print(
        "echoslice bench filter — synthetic ultrasound {}×{} u8; angle step {}°, n = {}, "
        "m = {}, step {} px; {} hardware threads\n",
        options.width, options.height, p.angle_step_deg, p.samples, p.length, p.step_px,
        std::thread::hardware_concurrency());
    fmt::print("{:<36} {:>10} {:>10}\n", "implementation", "scans/s", "ms/scan");
    const auto row = [](const std::string& name, double rate) {
      fmt::print("{:<36} {:>10.1f} {:>10.2f}\n", name, rate, 1e3 / rate);
    };
    row(fmt::format("fast, {} threads", threads), fast_rate);
    row("fast, 1 thread", single_rate);
    row("plain per-pixel (1 thread)", plain_rate);
    fmt::print("speed-up over plain: {:.1f}× ({} threads), {:.1f}× (1 thread)\n",
               fast_rate / plain_rate, threads, single_rate / plain_rate);

    nlohmann::json report;
    report["width"] = options.width;
    report["height"] = options.height;
    report["params"] = {{"angle_step_deg", p.angle_step_deg},
                        {"samples", p.samples},
                        {"length", p.length},
                        {"step_px", p.step_px}};
    report["threads"] = threads;
    report["fast_scans_per_s"] = fast_rate;
    report["fast_single_thread_scans_per_s"] = single_rate;
    report["plain_scans_per_s"] = plain_rate;
    report["speed_up"] = fast_rate / plain_rate;

    // Evidence: the phantom's boundaries under 4-look speckle.
    const filter::SpecklePhantom phantom =
        filter::make_speckle_phantom(options.width, options.height, 1);
    struct Candidate {
      const char* name;
      std::function<filter::FloatImage(const filter::FloatImage&)> run;
    };
    const std::vector<Candidate> candidates = {
        {"none", [](const filter::FloatImage& image) { return image; }},
        {"lowest-variance streamline",
         [&](const filter::FloatImage& image) { return fast.apply(image); }},
        {"median 3x3", filter::median_3x3},
        {"mean 3x3", filter::mean_3x3},
        {"bilateral r3 s1.5 r0.15",
         [](const filter::FloatImage& image) { return filter::bilateral(image); }},
    };
    const filter::BoundaryMeasures raw = filter::measure_boundaries(phantom, phantom.noisy);
    fmt::print(
        "\nboundaries on a {}×{} phantom (levels 0.25 / 0.5 / 0.8, straight edge at 20°, "
        "disc r = {:.0f} px) under 4-look speckle\n",
        options.width, options.height, phantom.disc_radius_px);
    fmt::print("{:<28} {:>10} {:>10} {:>10} {:>10} {:>10} {:>10}\n", "filter", "shift", "shift",
               "shift", "band rms", "flat rms", "noise");
    fmt::print("{:<28} {:>10} {:>10} {:>10} {:>10} {:>10} {:>10}\n", "", "clean px", "noisy px",
               "noisy rms", "noisy", "noisy", "reduction");
    report["evidence"] = nlohmann::json::array();
    for (const Candidate& c : candidates) {
      const filter::BoundaryMeasures clean =
          filter::measure_boundaries(phantom, c.run(phantom.clean));
      const filter::BoundaryMeasures noisy =
          filter::measure_boundaries(phantom, c.run(phantom.noisy));
      const double reduction = raw.flat_rms / noisy.flat_rms;
      fmt::print("{:<28} {:>+10.3f} {:>+10.3f} {:>10.3f} {:>10.4f} {:>10.4f} {:>9.2f}×\n", c.name,
                 clean.edge_shift_mean_px, noisy.edge_shift_mean_px, noisy.edge_shift_rms_px,
                 noisy.edge_band_rms, noisy.flat_rms, reduction);
      report["evidence"].push_back({{"filter", c.name},
                                    {"clean_edge_shift_mean_px", clean.edge_shift_mean_px},
                                    {"clean_edge_shift_rms_px", clean.edge_shift_rms_px},
                                    {"noisy_edge_shift_mean_px", noisy.edge_shift_mean_px},
                                    {"noisy_edge_shift_rms_px", noisy.edge_shift_rms_px},
                                    {"noisy_edge_band_rms", noisy.edge_band_rms},
                                    {"noisy_flat_rms", noisy.flat_rms},
                                    {"noise_reduction", reduction}});
    }
    if (options.json) {
      std::ofstream out(*options.json);
      out << report.dump(2) << "\n";
      if (!out) {
        fmt::print(stderr, "echoslice bench filter: {}: cannot write the report\n",
                   options.json->string());
        return 1;
      }
    }
    return 0;
  } catch (const std::exception& error) {
    fmt::print(stderr, "echoslice bench filter: {}\n", error.what());
    return 1;
  }
}

}  // namespace echoslice::cli
