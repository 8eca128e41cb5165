#include "echoslice/daemon/convert_command.hpp"

#include <cstdio>
#include <string>

#include <fmt/format.h>

#include "echoslice/daemon/progress.hpp"
#include "echoslice/io/survey_writer.hpp"

namespace echoslice::daemon {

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

}  // namespace echoslice::daemon
