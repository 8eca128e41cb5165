// echoslice: the command-line toolkit (synthesize surveys, inspect them; rendering and
// streaming commands arrive with their modules).

#include <cstdio>
#include <exception>
#include <map>
#include <string>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "echoslice/daemon/info_command.hpp"
#include "echoslice/daemon/synth_command.hpp"

namespace {

using namespace echoslice;

template <class T>
std::map<std::string, T> choices(std::initializer_list<std::pair<const std::string, T>> list) {
  return std::map<std::string, T>(list);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "echoslice — posed 2D acoustic scans (sonar pings, freehand ultrasound frames) to "
      "illuminated 3D volume renderings, without a voxel grid.\n"
      "Recorded surveys are directories of bitmaps with TOML headers (docs/formats.md)."};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("echoslice ") + ECHOSLICE_VERSION);

  daemon::SynthCommandOptions synth;
  std::string synth_kind = "sonar";
  std::string synth_track = "straight";
  std::string synth_pixel_format = "u8";
  std::string synth_bitmap;
  auto* synth_cmd = app.add_subcommand(
      "synth",
      "Write a synthetic survey: a vessel's ME70-like sonar fans over fish schools and a sea "
      "bottom, or a freehand ultrasound sweep over a phantom. Deterministic for a seed; also "
      "writes ground_truth.toml, the analytic scene.");
  synth_cmd->add_option("OUT", synth.output, "Survey directory to create (must be empty)")
      ->required();
  synth_cmd->add_option("--kind", synth_kind, "sonar | ultrasound")
      ->check(CLI::IsMember({"sonar", "ultrasound"}))
      ->capture_default_str();
  synth_cmd->add_option("--pings", synth.synthetic.pings, "Number of scans (pings or frames)")
      ->check(CLI::Range(1u, 1000000u))
      ->capture_default_str();
  synth_cmd->add_option("--track", synth_track,
                        "straight | turn (90° sonar, 60° ultrasound) | zigzag | loop (360°, "
                        "successive scans intersect)")
      ->check(CLI::IsMember({"straight", "turn", "zigzag", "loop"}))
      ->capture_default_str();
  synth_cmd->add_option("--seed", synth.synthetic.seed, "Random seed: same seed, same bytes")
      ->capture_default_str();
  synth_cmd->add_option("--width", synth.synthetic.width,
                        "Image width: beams (sonar, default 45) or pixels (ultrasound, 128)")
      ->check(CLI::Range(1u, 8192u));
  synth_cmd->add_option("--height", synth.synthetic.height,
                        "Image height: range samples (sonar, default 256) or pixels "
                        "(ultrasound, 160)")
      ->check(CLI::Range(1u, 8192u));
  synth_cmd->add_option("--pixel-format", synth_pixel_format, "u8 | u16 | f32")
      ->check(CLI::IsMember({"u8", "u16", "f32"}))
      ->capture_default_str();
  synth_cmd->add_option("--bitmap", synth_bitmap,
                        "png | tif | exr (default: png for u8/u16, exr for f32)")
      ->check(CLI::IsMember({"png", "tif", "exr"}));
  synth_cmd->add_flag("--force", synth.overwrite,
                      "Replace survey.toml, scans/ and ground_truth.toml in a non-empty OUT");
  bool no_ground_truth = false;
  synth_cmd->add_flag("--no-ground-truth", no_ground_truth, "Do not write ground_truth.toml");

  daemon::InfoCommandOptions info;
  auto* info_cmd = app.add_subcommand(
      "info",
      "Summarise a recorded survey: scan count, time span, mean rate, image sizes, geometry, "
      "world bounding box, and every problem found (file, line, field). Exit status 0: all "
      "scans valid; 1: some scans skipped; 2: input unusable.");
  info_cmd->add_option("INPUT", info.input, "Survey directory (holding survey.toml and scans/)")
      ->required();
  info_cmd->add_flag("--json", info.json, "Print the report as JSON");
  info_cmd->add_option("--max-width", info.limits.max_width, "Largest accepted image width")
      ->capture_default_str();
  info_cmd->add_option("--max-height", info.limits.max_height, "Largest accepted image height")
      ->capture_default_str();
  info_cmd->add_option("--orthonormal-tolerance", info.limits.orthonormal_tolerance,
                       "Largest accepted |RᵀR − I| element of a pose's rotation part")
      ->capture_default_str();

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& error) {
    return app.exit(error);
  }

  try {
    if (*synth_cmd) {
      synth.synthetic.kind = *io::parse_synthetic_kind(synth_kind);
      synth.synthetic.track = *io::parse_synthetic_track(synth_track);
      synth.synthetic.pixel_format = *io::parse_pixel_format(synth_pixel_format);
      if (!synth_bitmap.empty()) {
        synth.bitmap_format = choices<io::BitmapFormat>({{"png", io::BitmapFormat::Png},
                                                         {"tif", io::BitmapFormat::Tiff},
                                                         {"exr", io::BitmapFormat::Exr}})
                                  .at(synth_bitmap);
      }
      synth.ground_truth = !no_ground_truth;
      return daemon::run_synth_command(synth);
    }
    if (*info_cmd) return daemon::run_info_command(info);
  } catch (const std::exception& error) {
    fmt::print(stderr, "echoslice: {}\n", error.what());
    return 1;
  }
  return 0;
}
