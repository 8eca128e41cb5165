#include "shared_flags.hpp"

#include <cstdio>

#include <fmt/format.h>
#include <CLI/CLI.hpp>

namespace echoslice::cli {

void add_recording_flags(CLI::App& command, RecordingFlags& flags) {
  command
      .add_option("--calibration", flags.calibration,
                  "PLUS device-set XML with the probe calibration (ImageToProbe, clip "
                  "rectangle, fan) for a .mha/.mhd/.nrrd sequence")
      ->check(CLI::ExistingFile);
  command.add_option("--db-range", flags.db_range,
                     "Sonar amplitudes MIN,MAX in dB mapped to intensities 0..1 (default "
                     "-40,20)");
  command.add_option("--sonar-pixels", flags.sonar_pixels, "Sonar scan pixels: u8 | f32")
      ->check(CLI::IsMember({"u8", "f32"}))
      ->capture_default_str();
}

bool apply_recording_flags(const RecordingFlags& flags, io::RecordingOptions& options,
                           const char* command) {
  if (!flags.calibration.empty()) options.calibration = flags.calibration;
  if (!flags.db_range.empty()) {
    auto range = io::parse_db_range(flags.db_range);
    if (!range) {
      fmt::print(stderr, "echoslice {}: --db-range: {}\n", command, range.error().message);
      return false;
    }
    options.db_range = range.value();
  }
  options.sonar_pixel_format = *io::parse_pixel_format(flags.sonar_pixels);
  return true;
}

void add_bitmap_flag(CLI::App& command, std::string& bitmap) {
  command.add_option("--bitmap", bitmap, "png | tif | exr (default: png for u8/u16, exr for f32)")
      ->check(CLI::IsMember({"png", "tif", "exr"}));
}

std::optional<io::BitmapFormat> bitmap_format_flag(const std::string& bitmap) {
  if (bitmap == "png") return io::BitmapFormat::Png;
  if (bitmap == "tif") return io::BitmapFormat::Tiff;
  if (bitmap == "exr") return io::BitmapFormat::Exr;
  return std::nullopt;  // not given (CLI11 checked the spelling)
}

void add_filter_params(CLI::App& command, filter::StreamlineFilterParams& params) {
  command.add_option("--step-deg", params.angle_step_deg, "Angular step δ between directions")
      ->check(CLI::Range(0.1, 90.0))
      ->capture_default_str();
  command.add_option("--samples", params.samples, "n: samples each way per direction")
      ->check(CLI::Range(1u, 64u))
      ->capture_default_str();
  command.add_option("--length", params.length, "m: RK4 steps each way along the streamline")
      ->check(CLI::Range(0u, 64u))
      ->capture_default_str();
  command.add_option("--rk4-step", params.step_px, "Sample and RK4 step in pixels")
      ->check(CLI::Range(0.05, 8.0))
      ->capture_default_str();
  command.add_option("--threads", params.threads, "Worker threads (0: all cores)")
      ->check(CLI::Range(0u, 256u))
      ->capture_default_str();
}

}  // namespace echoslice::cli
