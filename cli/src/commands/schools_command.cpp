#include "commands/schools_command.hpp"

#include <cstdio>
#include <fstream>
#include <memory>
#include <string>

#include <fmt/format.h>
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "command.hpp"
#include "echoslice/daemon/pipeline/school_json.hpp"
#include "echoslice/reconstruction/scan_store.hpp"
#include "echoslice/render/core/view_defaults.hpp"
#include "progress.hpp"
#include "shared_flags.hpp"

namespace echoslice::cli {

int run_schools_command(const SchoolsCommandOptions& options) {
  auto recording = io::open_recording(options.input, options.recording);
  if (!recording) {
    fmt::print(stderr, "echoslice schools: {}\n", recording.error().message);
    return 2;
  }
  const auto entries = static_cast<std::uint32_t>(recording->scan_count());
  // Two layers are enough: each scan's valid extent and seabed are decided as it is stored.
  reconstruction::ScanStore store(2, std::nullopt, 1, options.near_field, options.seabed);
  std::unique_ptr<reconstruction::SchoolDetector> detector;
  std::optional<io::DbScale> db;
  std::uint64_t pings = 0, seabed_pings = 0;
  Progress progress(fmt::format("schools {}", options.input.string()), entries);
  const io::SurveyReadReport report = recording->read(
      [&](io::Scan&& scan) {
        if (!store.empty() && !(scan.timestamp_s > store.newest().timestamp_s)) return;
        if (!detector) {
          reconstruction::SchoolDetection rule = options.rule;
          rule.threshold =
              options.threshold.value_or(render::auto_outline_threshold(scan.metadata));
          detector = std::make_unique<reconstruction::SchoolDetector>(rule);
          db = scan.metadata.db;
        }
        const reconstruction::LayerUpload upload = store.insert(scan);
        const reconstruction::StoredScan& stored = store.layer(upload.layer);
        seabed_pings += !stored.seabed_rows.empty();
        detector->add(scan, stored.valid, stored.seabed_rows);
        ++pings;
      },
      [&](std::size_t done) { progress.update(done); });
  progress.finish();
  for (const std::string& problem : report.problems) {
    fmt::print(stderr, "echoslice schools: skipped {}\n", problem);
  }
  if (!detector) {
    fmt::print(stderr, "echoslice schools: {}: no valid scans\n", options.input.string());
    return 1;
  }
  detector->finish();
  const std::vector<reconstruction::School> schools = detector->schools();
  nlohmann::json out = {{"input", options.input.string()},
                        {"pings", pings},
                        {"pings_with_seabed", seabed_pings},
                        {"rule", daemon::school_rule_json(detector->rule())},
                        {"schools", nlohmann::json::array()}};
  for (const reconstruction::School& school : schools) {
    out["schools"].push_back(daemon::school_json(school, db));
  }
  if (options.json) {
    std::ofstream file(*options.json);
    file << out.dump(2) << '\n';
    if (!file) {
      fmt::print(stderr, "echoslice schools: {}: cannot write\n", options.json->string());
      return 1;
    }
  }
  const bool sv = db && db->quantity == io::DbQuantity::Sv;
  fmt::print("{} schools in {} pings (threshold {:.3f}{}, seabed left out on {} pings){}\n",
             schools.size(), pings, detector->rule().threshold,
             db ? fmt::format(" = {:.1f} dB", db->db(detector->rule().threshold)) : "",
             seabed_pings,
             options.json ? fmt::format(" → {}", options.json->string()) : std::string());
  if (!schools.empty()) {
    fmt::print("{:>4}  {:>24}  {:>7}  {:>10}  {:>9}  {:>11}\n", "id", "centroid (m)", "depth",
               "volume m³", sv ? "mean Sv" : "mean", "pings");
  }
  for (const reconstruction::School& s : schools) {
    fmt::print(
        "{:>4}  {:>7.1f} {:>7.1f} {:>8.1f}  {:>6.1f}m  {:>10.1f}  {:>9}  {:>5}–{:<5}\n", s.id,
        s.centroid_m.x, s.centroid_m.y, s.centroid_m.z, s.depth_m(), s.volume_m3,
        s.mean_db ? fmt::format("{:.1f} dB", *s.mean_db) : fmt::format("{:.3f}", s.mean_intensity),
        s.first_ping, s.last_ping);
  }
  return report.skipped > 0 ? 1 : 0;
}

void add_schools_command(CLI::App& app, Commands& commands) {
  struct State {
    SchoolsCommandOptions options;
    RecordingFlags recording;
    std::string json;
    std::string threshold = "auto";
  };
  auto state = std::make_shared<State>();
  SchoolsCommandOptions& o = state->options;
  auto* command = app.add_subcommand(
      "schools",
      "Detect fish schools in a sonar recording as its pings arrive: connected regions of "
      "samples at or above the threshold and above the sea bottom, linked across pings "
      "(docs/rendering.md, \"Schools\"). Prints each school's id, centroid, depth, volume (m³ "
      "of the swept slabs, no voxels) and mean level; --json writes them all. Exit status 0: "
      "every scan used; 1: some skipped or the JSON unwritable; 2: input unusable.");
  command->add_option("INPUT", o.input, kInputHelp)->required();
  add_recording_flags(*command, state->recording);
  command->add_option("--json", state->json, "Write the schools as JSON to this file");
  command
      ->add_option("--threshold", state->threshold,
                   "Intensity in [0, 1] a member sample reaches, or auto (Sv data: -50 dB; "
                   "else 0.75)")
      ->capture_default_str();
  command
      ->add_option("--min-samples", o.rule.min_samples,
                   "Smallest region of one ping that counts (smaller: speckle)")
      ->capture_default_str();
  command
      ->add_option("--link-distance", o.rule.link_distance_m,
                   "Metres (beyond the fan's travel) within which a ping's region joins a school")
      ->capture_default_str();
  command
      ->add_option("--close-after", o.rule.close_after_pings,
                   "Pings without a region after which a school closes")
      ->capture_default_str();
  command->add_option("--min-length", o.rule.min_length_m, "Shortest school reported, metres")
      ->capture_default_str();
  command->add_option("--min-height", o.rule.min_height_m, "Lowest school reported, metres")
      ->capture_default_str();
  command->add_option("--min-volume", o.rule.min_volume_m3, "Smallest school reported, m³")
      ->capture_default_str();
  command
      ->add_option("--back-step", o.seabed.back_step_m,
                   "The seabed begins this far above the bottom echo's top, metres")
      ->capture_default_str();
  commands.push_back(
      {command, [state] {
         if (!apply_recording_flags(state->recording, state->options.recording, "schools")) {
           return 2;
         }
         if (state->threshold != "auto") {
           try {
             const double t = std::stod(state->threshold);
             if (!(t >= 0.0 && t <= 1.0)) throw std::out_of_range("");
             state->options.threshold = t;
           } catch (const std::exception&) {
             fmt::print(stderr,
                        "echoslice schools: --threshold {}: must be auto or an "
                        "intensity in [0, 1]\n",
                        state->threshold);
             return 2;
           }
         }
         if (!state->json.empty()) state->options.json = state->json;
         return run_schools_command(state->options);
       }});
}

}  // namespace echoslice::cli
