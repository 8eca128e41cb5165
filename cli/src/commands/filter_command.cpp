#include "commands/filter_command.hpp"

#include <chrono>
#include <cstdio>
#include <memory>
#include <string>

#include <fmt/format.h>
#include <CLI/CLI.hpp>

#include "command.hpp"
#include "echoslice/filter/scan_stack.hpp"
#include "echoslice/io/survey/survey_writer.hpp"
#include "progress.hpp"
#include "shared_flags.hpp"

namespace echoslice::cli {

namespace {

// The whole stack in memory (a sweep exported as a volume: tens of MB), checked, filtered as
// one volume, written scan by scan.
int filter_as_volume(const FilterCommandOptions& options, const io::Recording& recording,
                     io::SurveyWriter& writer) {
  std::vector<io::Scan> scans;
  const io::SurveyReadReport report =
      recording.read([&](io::Scan&& scan) { scans.push_back(std::move(scan)); });
  for (const std::string& problem : report.problems) {
    fmt::print(stderr, "echoslice filter: {}\n", problem);
  }
  if (report.skipped > 0) {
    fmt::print(stderr,
               "echoslice filter: --volume needs every scan of the stack; {} were unusable\n",
               report.skipped);
    return 1;
  }
  filter::StreamlineFilter3DParams params;
  params.base = options.params;
  filter::ScanStackOptions stack;
  stack.spacing =
      options.physical_spacing ? filter::StackSpacing::kPhysical : filter::StackSpacing::kVoxels;
  const auto start = std::chrono::steady_clock::now();
  if (io::Status filtered = filter::filter_scan_stack(scans, params, stack); !filtered) {
    fmt::print(stderr, "echoslice filter: {}: --volume: {}\n", options.input.string(),
               filtered.error().message);
    return 1;
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  for (const io::Scan& scan : scans) {
    if (io::Status written = writer.write(scan); !written) {
      fmt::print(stderr, "echoslice filter: {}\n", written.error().message);
      return 1;
    }
  }
  const io::Scan& first = scans.front();
  fmt::print("filtered {} as a {}×{}×{} volume in {:.2f} s ({:.2f} M voxels/s) → {}\n",
             options.input.string(), first.valid_rect().width, first.valid_rect().height,
             scans.size(), seconds,
             static_cast<double>(first.valid_rect().width) * first.valid_rect().height *
                 static_cast<double>(scans.size()) / seconds / 1e6,
             options.output.string());
  return 0;
}

}  // namespace

int run_filter_command(const FilterCommandOptions& options) {
  if (io::Status usable = filter::validate(options.params); !usable) {
    fmt::print(stderr, "echoslice filter: {}\n", usable.error().message);
    return 1;
  }
  auto recording = io::open_recording(options.input, options.recording);
  if (!recording) {
    fmt::print(stderr, "echoslice filter: {}\n", recording.error().message);
    return 2;
  }
  io::SurveyManifest manifest = recording->manifest();
  const filter::StreamlineFilterParams& p = options.params;
  const std::string note = fmt::format(
      "lowest-variance streamline filtered (angle step {}°, n = {}, m = {}, step {} px)",
      p.angle_step_deg, p.samples, p.length, p.step_px);
  manifest.description = manifest.description.empty() ? note : manifest.description + "; " + note;
  auto writer = io::SurveyWriter::create(options.output, std::move(manifest),
                                         {options.bitmap_format, options.overwrite});
  if (!writer) {
    fmt::print(stderr, "echoslice filter: {}\n", writer.error().message);
    return 1;
  }
  if (options.volume) return filter_as_volume(options, *recording, *writer);
  const filter::StreamlineFilter streamline(options.params);
  Progress progress(fmt::format("filter {}", options.input.string()), recording->scan_count());
  std::optional<std::string> write_failure;
  double filter_s = 0.0;
  const io::SurveyReadReport report = recording->read(
      [&](io::Scan&& scan) {
        if (write_failure) return;
        const auto start = std::chrono::steady_clock::now();
        const io::Scan filtered = streamline.apply(scan);
        filter_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        if (io::Status written = writer->write(filtered); !written) {
          write_failure = written.error().message;
        }
      },
      [&](std::size_t done) { progress.update(done); });
  progress.finish();
  for (const std::string& warning : report.warnings) {
    fmt::print(stderr, "echoslice filter: warning: {}\n", warning);
  }
  for (const std::string& problem : report.problems) {
    fmt::print(stderr, "echoslice filter: skipped {}\n", problem);
  }
  if (write_failure) {
    fmt::print(stderr, "echoslice filter: {}\n", *write_failure);
    return 1;
  }
  fmt::print("filtered {} ({}): {} scans written ({:.1f} ms per scan filtering), {} skipped → {}\n",
             options.input.string(), io::to_string(recording->format()), writer->written(),
             writer->written() ? 1e3 * filter_s / static_cast<double>(writer->written()) : 0.0,
             report.skipped, options.output.string());
  return report.skipped == 0 ? 0 : 1;
}

void add_filter_command(CLI::App& app, Commands& commands) {
  struct State {
    FilterCommandOptions options;
    RecordingFlags recording;
    std::string bitmap;
  };
  auto state = std::make_shared<State>();
  FilterCommandOptions& filter_options = state->options;
  auto* command = app.add_subcommand(
      "filter",
      "Reduce speckle with lowest-variance streamline filtering (Paper E): per pixel the "
      "direction of lowest sample variance, then the mean along its RK4 streamline; writes a "
      "survey directory. Fans are filtered in beam × range index space (docs/filtering.md). "
      "Exit status 0: every scan written; 1: some skipped or writing failed; 2: input "
      "unusable.");
  command->add_option("INPUT", filter_options.input, kInputHelp)->required();
  command->add_option("-o,--output", filter_options.output, "Survey directory to create")
      ->required();
  add_recording_flags(*command, state->recording);
  add_filter_params(*command, filter_options.params);
  add_bitmap_flag(*command, state->bitmap);
  command->add_flag("--force", filter_options.overwrite,
                    "Replace survey.toml and scans/ in a non-empty output directory");
  command->add_flag("--volume", filter_options.volume,
                    "The 3D variant: the scans are a stack of parallel, equally spaced "
                    "Cartesian scans (a sweep exported as a volume), filtered as one volume "
                    "with directions from rotations in the XY and XZ planes");
  command->add_flag("--physical-spacing", filter_options.physical_spacing,
                    "With --volume: steps and directions in metres (anisotropic voxels), "
                    "not in voxels");
  commands.push_back({command, [state] {
                        FilterCommandOptions& options = state->options;
                        if (!apply_recording_flags(state->recording, options.recording, "filter"))
                          return 2;
                        options.bitmap_format = bitmap_format_flag(state->bitmap);
                        return run_filter_command(options);
                      }});
}

}  // namespace echoslice::cli
