#include "echoslice/daemon/synth_command.hpp"

#include <cstdio>
#include <fstream>

#include <fmt/format.h>

#include "echoslice/daemon/progress.hpp"
#include "echoslice/io/survey_writer.hpp"

namespace echoslice::daemon {

int run_synth_command(const SynthCommandOptions& options) {
  const io::SyntheticSurvey survey(options.synthetic);
  io::SurveyWriterOptions writer_options;
  writer_options.bitmap_format = options.bitmap_format;
  writer_options.overwrite = options.overwrite;
  auto writer = io::SurveyWriter::create(options.output, survey.manifest(), writer_options);
  if (!writer) {
    fmt::print(stderr, "echoslice synth: {}\n", writer.error().message);
    return 1;
  }
  Progress progress(fmt::format("synth {}", options.output.string()), survey.size());
  for (std::uint32_t i = 0; i < survey.size(); ++i) {
    if (io::Status written = writer->write(survey.scan(i)); !written) {
      fmt::print(stderr, "echoslice synth: {}\n", written.error().message);
      return 1;
    }
    progress.update(i + 1);
  }
  if (options.ground_truth) {
    const auto path = options.output / "ground_truth.toml";
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    const std::string text = survey.ground_truth_toml();
    out.write(text.data(), static_cast<std::streamsize>(text.size()));
    if (!out) {
      fmt::print(stderr, "echoslice synth: {}: cannot write the ground truth\n", path.string());
      return 1;
    }
  }
  progress.finish();
  fmt::print("wrote {} {} scans to {}\n", survey.size(), io::to_string(options.synthetic.kind),
             options.output.string());
  return 0;
}

}  // namespace echoslice::daemon
