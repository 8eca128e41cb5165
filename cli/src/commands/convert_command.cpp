#include "commands/convert_command.hpp"

#include <cstdio>
#include <memory>
#include <string>

#include <fmt/format.h>
#include <CLI/CLI.hpp>

#include "command.hpp"
#include "echoslice/io/survey/survey_writer.hpp"
#include "progress.hpp"
#include "shared_flags.hpp"

namespace echoslice::cli {

int run_convert_command(const ConvertCommandOptions& options) {
  auto recording = io::open_recording(options.input, options.recording);
  if (!recording) {
    fmt::print(stderr, "echoslice convert: {}\n", recording.error().message);
    return 2;
  }
  auto writer = io::SurveyWriter::create(options.output, recording->manifest(),
                                         {options.bitmap_format, options.overwrite});
  if (!writer) {
    fmt::print(stderr, "echoslice convert: {}\n", writer.error().message);
    return 1;
  }
  Progress progress(fmt::format("convert {}", options.input.string()), recording->scan_count());
  std::optional<std::string> write_failure;
  const io::SurveyReadReport report = recording->read(
      [&](io::Scan&& scan) {
        if (write_failure) return;
        if (io::Status written = writer->write(scan); !written) {
          write_failure = written.error().message;
        }
      },
      [&](std::size_t done) { progress.update(done); });
  progress.finish();
  for (const std::string& warning : report.warnings) {
    fmt::print(stderr, "echoslice convert: warning: {}\n", warning);
  }
  for (const std::string& problem : report.problems) {
    fmt::print(stderr, "echoslice convert: skipped {}\n", problem);
  }
  if (write_failure) {
    fmt::print(stderr, "echoslice convert: {}\n", *write_failure);
    return 1;
  }
  fmt::print("converted {} ({}): {} scans written, {} skipped → {}\n", options.input.string(),
             io::to_string(recording->format()), writer->written(), report.skipped,
             options.output.string());
  return report.skipped == 0 ? 0 : 1;
}

void add_convert_command(CLI::App& app, Commands& commands) {
  struct State {
    ConvertCommandOptions options;
    RecordingFlags recording;
    std::string bitmap;
  };
  auto state = std::make_shared<State>();
  ConvertCommandOptions& convert = state->options;
  auto* command = app.add_subcommand(
      "convert",
      "Write a recording (PLUS sequence, Kongsberg KMALL water column, or a survey) as a "
      "survey directory: survey.toml and one bitmap with a TOML header per scan. Exit status "
      "0: every scan written; 1: some skipped or writing failed; 2: input unusable.");
  command->add_option("INPUT", convert.input, kInputHelp)->required();
  command->add_option("-o,--output", convert.output, "Survey directory to create")->required();
  add_recording_flags(*command, state->recording);
  add_bitmap_flag(*command, state->bitmap);
  command->add_flag("--force", convert.overwrite,
                    "Replace survey.toml and scans/ in a non-empty output directory");
  commands.push_back({command, [state] {
                        ConvertCommandOptions& options = state->options;
                        if (!apply_recording_flags(state->recording, options.recording, "convert"))
                          return 2;
                        options.bitmap_format = bitmap_format_flag(state->bitmap);
                        return run_convert_command(options);
                      }});
}

}  // namespace echoslice::cli
