#include "bench/schools_bench.hpp"

#include <algorithm>
#include <chrono>
#include <fstream>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "echoslice/io/synthetic/synthetic_survey.hpp"
#include "echoslice/reconstruction/scan_store.hpp"
#include "echoslice/reconstruction/school_detection.hpp"
#include "echoslice/render/core/view_defaults.hpp"

namespace echoslice::cli {

namespace {

using Clock = std::chrono::steady_clock;

double median(std::vector<double> v) {
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

double percentile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(q * static_cast<double>(v.size())))];
}

}  // namespace

int run_bench_schools(const BenchSchoolsOptions& options) {
  io::SyntheticOptions synth;
  synth.pings = options.pings;
  synth.width = options.width;
  synth.height = options.height;
  const io::SyntheticSurvey survey(synth);
  using reconstruction::NearField;
  using reconstruction::Seabed;
  // The same near field in all three; the bottom off in the first (the store alone).
  reconstruction::ScanStore plain(4, std::nullopt, 1, {NearField::Mode::Saturated},
                                  {Seabed::Mode::Off, 0.5, {}});
  reconstruction::ScanStore with_seabed(4, std::nullopt, 1, {NearField::Mode::Saturated},
                                        {Seabed::Mode::Auto, 0.5, {}});
  reconstruction::ScanStore with_schools(4, std::nullopt, 1, {NearField::Mode::Saturated},
                                         {Seabed::Mode::Auto, 0.5, {}});
  reconstruction::SchoolDetection rule;
  rule.threshold = render::auto_outline_threshold(survey.scan(0).metadata);
  reconstruction::SchoolDetector detector(rule);
  std::vector<double> store_ms, seabed_ms, schools_ms;
  const auto ms_since = [](Clock::time_point t) {
    return std::chrono::duration<double, std::milli>(Clock::now() - t).count();
  };
  for (std::uint32_t i = 0; i < survey.size(); ++i) {
    const io::Scan scan = survey.scan(i);
    auto t = Clock::now();
    plain.insert(scan);
    store_ms.push_back(ms_since(t));
    t = Clock::now();
    with_seabed.insert(scan);
    seabed_ms.push_back(ms_since(t));
    t = Clock::now();
    const reconstruction::LayerUpload upload = with_schools.insert(scan);
    const reconstruction::StoredScan& stored = with_schools.layer(upload.layer);
    detector.add(scan, stored.valid, stored.seabed_rows);
    schools_ms.push_back(ms_since(t));
  }
  detector.finish();
  const double store = median(store_ms), seabed = median(seabed_ms), schools = median(schools_ms);
  const double ping_period_ms = 1000.0 / 20.0;
  fmt::print("{} pings of {}×{} synthetic sonar, median ms a ping (p99):\n", options.pings,
             options.width, options.height);
  fmt::print("  store alone            {:7.2f}  ({:.2f})\n", store, percentile(store_ms, 0.99));
  fmt::print("  + sea bottom, seabed   {:7.2f}  ({:.2f})\n", seabed, percentile(seabed_ms, 0.99));
  fmt::print("  + school detection     {:7.2f}  ({:.2f})\n", schools, percentile(schools_ms, 0.99));
  fmt::print(
      "bottom and schools add {:.2f} ms a ping ({:.1f}× the store alone): {:.1f} % of the "
      "{:.0f} ms between pings at 20 pings/s; {} schools found\n",
      schools - store, schools / store, 100.0 * (schools - store) / ping_period_ms, ping_period_ms,
      detector.schools().size());
  if (options.json) {
    const nlohmann::json report = {
        {"pings", options.pings},
        {"width", options.width},
        {"height", options.height},
        {"median_ms", {{"store", store}, {"seabed", seabed}, {"schools", schools}}},
        {"p99_ms",
         {{"store", percentile(store_ms, 0.99)},
          {"seabed", percentile(seabed_ms, 0.99)},
          {"schools", percentile(schools_ms, 0.99)}}},
        {"added_ms_per_ping", schools - store},
        {"share_of_ping_period_at_20_hz", (schools - store) / ping_period_ms},
        {"schools", detector.schools().size()}};
    std::ofstream out(*options.json);
    out << report.dump(2) << '\n';
    if (!out) {
      fmt::print(stderr, "echoslice bench schools: {}: cannot write\n", options.json->string());
      return 1;
    }
  }
  return 0;
}

}  // namespace echoslice::cli
