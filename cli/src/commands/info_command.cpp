#include "commands/info_command.hpp"

#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "command.hpp"
#include "echoslice/io/recordings/recording.hpp"
#include "echoslice/io/survey/survey_summary.hpp"
#include "progress.hpp"
#include "shared_flags.hpp"

namespace echoslice::cli {

namespace {

struct InfoReport {
  std::string input;
  std::string format;
  std::string name;
  std::size_t skipped = 0;
  io::SurveySummary summary;
  std::vector<std::string> problems;
  std::vector<std::string> warnings;
};

void print_text(const InfoReport& r) {
  const io::SurveySummary& s = r.summary;
  if (r.format == "survey") {
    fmt::print("survey:       {}\n", r.input);
  } else {
    fmt::print("recording:    {} ({})\n", r.input, r.format);
  }
  if (!r.name.empty()) fmt::print("name:         {}\n", r.name);
  fmt::print("scans:        {} scans loaded, {} skipped\n", s.scan_count(), r.skipped);
  if (s.scan_count() > 0) {
    fmt::print("sequence:     {} to {}\n", s.first_sequence(), s.last_sequence());
    fmt::print("time span:    {:.3f} s (timestamps {:.3f} to {:.3f} s)\n", s.time_span_s(),
               s.first_timestamp_s(), s.last_timestamp_s());
    fmt::print("mean rate:    {:.3f} scans/s\n", s.mean_rate_hz());
    fmt::print("track:        {:.2f} m, mean speed {:.3f} m/s\n", s.track_length_m(),
               s.mean_speed_m_s());
    for (const auto& [size, count] : s.image_sizes()) {
      fmt::print("image size:   {} × {} pixels ({} scans)\n", size.first, size.second, count);
    }
    for (const auto& [format, count] : s.pixel_formats()) {
      fmt::print("pixels:       {} ({} scans)\n", io::to_string(format), count);
    }
    for (const auto& [description, count] : s.geometries()) {
      fmt::print("geometry:     {} ({} scans)\n", description, count);
    }
    for (const auto& [description, count] : s.metadata()) {
      fmt::print("data:         {} ({} scans)\n", description, count);
    }
    if (s.scans_with_bottom() > 0) {
      fmt::print("bottom:       the sounder's, on {} of {} beams ({} scans)\n",
                 s.bottom_detections(), s.bottom_beams(), s.scans_with_bottom());
    }
    const io::Aabb& b = s.world_bounds();
    fmt::print(
        "world bounds: x {:.3f} to {:.3f}, y {:.3f} to {:.3f}, z {:.3f} to {:.3f} m "
        "(size {:.3f} × {:.3f} × {:.3f} m)\n",
        b.min.x, b.max.x, b.min.y, b.max.y, b.min.z, b.max.z, b.size().x, b.size().y, b.size().z);
  }
  if (r.problems.empty() && r.warnings.empty()) {
    fmt::print("warnings:     none\n");
  }
  if (!r.problems.empty()) {
    fmt::print("problems ({} scans skipped):\n", r.skipped);
    for (const std::string& p : r.problems) fmt::print("  {}\n", p);
  }
  if (!r.warnings.empty()) {
    fmt::print("warnings:\n");
    for (const std::string& w : r.warnings) fmt::print("  {}\n", w);
  }
}

void print_json(const InfoReport& r) {
  const io::SurveySummary& s = r.summary;
  nlohmann::json j;
  j["input"] = r.input;
  j["format"] = r.format;
  j["name"] = r.name;
  j["scans"] = s.scan_count();
  j["skipped"] = r.skipped;
  j["first_sequence"] = s.first_sequence();
  j["last_sequence"] = s.last_sequence();
  j["first_timestamp_s"] = s.first_timestamp_s();
  j["last_timestamp_s"] = s.last_timestamp_s();
  j["time_span_s"] = s.time_span_s();
  j["mean_rate_hz"] = s.mean_rate_hz();
  j["track_length_m"] = s.track_length_m();
  j["mean_speed_m_s"] = s.mean_speed_m_s();
  j["image_sizes"] = nlohmann::json::array();
  for (const auto& [size, count] : s.image_sizes()) {
    j["image_sizes"].push_back({{"width", size.first}, {"height", size.second}, {"scans", count}});
  }
  j["pixel_formats"] = nlohmann::json::object();
  for (const auto& [format, count] : s.pixel_formats()) {
    j["pixel_formats"][std::string(io::to_string(format))] = count;
  }
  j["geometries"] = nlohmann::json::object();
  for (const auto& [description, count] : s.geometries()) j["geometries"][description] = count;
  j["data"] = nlohmann::json::object();
  for (const auto& [description, count] : s.metadata()) j["data"][description] = count;
  j["bottom"] = {{"scans", s.scans_with_bottom()},
                 {"beams", s.bottom_beams()},
                 {"detections", s.bottom_detections()}};
  if (s.scan_count() > 0) {
    const io::Aabb& b = s.world_bounds();
    j["world_bounds_m"] = {{"min", {b.min.x, b.min.y, b.min.z}},
                           {"max", {b.max.x, b.max.y, b.max.z}}};
  }
  j["problems"] = r.problems;
  j["warnings"] = r.warnings;
  fmt::print("{}\n", j.dump(2, ' ', false, nlohmann::json::error_handler_t::replace));
}

}  // namespace

int run_info_command(const InfoCommandOptions& options) {
  io::RecordingOptions recording_options = options.recording;
  recording_options.limits = options.limits;
  auto recording = io::open_recording(options.input, recording_options);
  if (!recording) {
    fmt::print(stderr, "echoslice info: {}\n", recording.error().message);
    return 2;
  }
  InfoReport report;
  report.input = options.input.string();
  report.format = io::to_string(recording->format());
  report.name = recording->manifest().name;
  Progress progress(fmt::format("info {}", options.input.string()), recording->scan_count());
  io::SurveyReadReport read = recording->read([&](io::Scan&& scan) { report.summary.add(scan); },
                                              [&](std::size_t done) { progress.update(done); });
  progress.finish();
  report.skipped = read.skipped;
  report.problems = std::move(read.problems);
  report.warnings = std::move(read.warnings);
  if (options.json) {
    print_json(report);
  } else {
    print_text(report);
  }
  return report.skipped == 0 ? 0 : 1;
}

void add_info_command(CLI::App& app, Commands& commands) {
  struct State {
    InfoCommandOptions options;
    RecordingFlags recording;
  };
  auto state = std::make_shared<State>();
  InfoCommandOptions& info = state->options;
  auto* command = app.add_subcommand(
      "info",
      "Summarise a recorded survey: scan count, time span, mean rate, image sizes, geometry, "
      "world bounding box, and every problem found (file, line, field). Exit status 0: all "
      "scans valid; 1: some scans skipped; 2: input unusable.");
  command->add_option("INPUT", info.input, kInputHelp)->required();
  add_recording_flags(*command, state->recording);
  command->add_flag("--json", info.json, "Print the report as JSON");
  command->add_option("--max-width", info.limits.max_width, "Largest accepted image width")
      ->capture_default_str();
  command->add_option("--max-height", info.limits.max_height, "Largest accepted image height")
      ->capture_default_str();
  command
      ->add_option("--orthonormal-tolerance", info.limits.orthonormal_tolerance,
                   "Largest accepted |RᵀR − I| element of a pose's rotation part")
      ->capture_default_str();
  commands.push_back(
      {command, [state] {
         if (!apply_recording_flags(state->recording, state->options.recording, "info")) return 2;
         return run_info_command(state->options);
       }});
}

}  // namespace echoslice::cli
