#include "commands/synth_command.hpp"

#include <cstdio>
#include <fstream>
#include <memory>

#include <fmt/format.h>
#include <CLI/CLI.hpp>

#include "command.hpp"
#include "echoslice/io/survey/survey_writer.hpp"
#include "progress.hpp"
#include "shared_flags.hpp"

namespace echoslice::cli {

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

void add_synth_command(CLI::App& app, Commands& commands) {
  struct State {
    SynthCommandOptions options;
    std::string kind = "sonar";
    std::string track = "straight";
    std::string pixel_format = "u8";
    std::string bitmap;
    bool no_ground_truth = false;
  };
  auto state = std::make_shared<State>();
  SynthCommandOptions& synth = state->options;
  auto* command = app.add_subcommand(
      "synth",
      "Write a synthetic survey: a vessel's ME70-like sonar fans over fish schools and a sea "
      "bottom (intensities Sv, -90 dB to 0 dB), or a freehand ultrasound sweep over a phantom "
      "(specular surfaces over speckle, 60 dB displayed). Deterministic for a seed; also "
      "writes ground_truth.toml, the analytic scene (docs/formats.md).");
  command->add_option("OUT", synth.output, "Survey directory to create (must be empty)")
      ->required();
  command->add_option("--kind", state->kind, "sonar | ultrasound")
      ->check(CLI::IsMember({"sonar", "ultrasound"}))
      ->capture_default_str();
  command->add_option("--pings", synth.synthetic.pings, "Number of scans (pings or frames)")
      ->check(CLI::Range(1u, 1000000u))
      ->capture_default_str();
  command
      ->add_option("--track", state->track,
                   "straight | turn (90° sonar, 60° ultrasound) | zigzag | loop (360°, "
                   "successive scans intersect)")
      ->check(CLI::IsMember({"straight", "turn", "zigzag", "loop"}))
      ->capture_default_str();
  command->add_option("--seed", synth.synthetic.seed, "Random seed: same seed, same bytes")
      ->capture_default_str();
  command
      ->add_option("--width", synth.synthetic.width,
                   "Image width: beams (sonar, default 45) or pixels (ultrasound, 128)")
      ->check(CLI::Range(1u, 8192u));
  command
      ->add_option("--height", synth.synthetic.height,
                   "Image height: range samples (sonar, default 256) or pixels "
                   "(ultrasound, 160)")
      ->check(CLI::Range(1u, 8192u));
  command->add_option("--pixel-format", state->pixel_format, "u8 | u16 | f32")
      ->check(CLI::IsMember({"u8", "u16", "f32"}))
      ->capture_default_str();
  add_bitmap_flag(*command, state->bitmap);
  command->add_flag("--force", synth.overwrite,
                    "Replace survey.toml, scans/ and ground_truth.toml in a non-empty OUT");
  command->add_flag("--stabilised", synth.synthetic.stabilised,
                    "Sonar: beams stabilised against roll and pitch (the ME70's are)");
  command->add_flag("--no-ground-truth", state->no_ground_truth, "Do not write ground_truth.toml");
  commands.push_back({command, [state] {
                        SynthCommandOptions& options = state->options;
                        options.synthetic.kind = *io::parse_synthetic_kind(state->kind);
                        options.synthetic.track = *io::parse_synthetic_track(state->track);
                        options.synthetic.pixel_format =
                            *io::parse_pixel_format(state->pixel_format);
                        options.bitmap_format = bitmap_format_flag(state->bitmap);
                        options.ground_truth = !state->no_ground_truth;
                        return run_synth_command(options);
                      }});
}

}  // namespace echoslice::cli
