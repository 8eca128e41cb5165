#pragma once
// `echoslice convert`: a recording (PLUS sequence, KMALL pair, or a survey) written as a survey
// directory (docs/formats.md), scan by scan.

#include <filesystem>
#include <optional>

#include "echoslice/io/recordings/recording.hpp"
#include "echoslice/io/survey/scan_files.hpp"

namespace echoslice::cli {

struct ConvertCommandOptions {
  std::filesystem::path input;
  std::filesystem::path output;
  io::RecordingOptions recording;
  std::optional<io::BitmapFormat> bitmap_format;
  bool overwrite = false;
};

// Exit status: 0 every scan written; 1 some scans skipped (listed) or writing failed;
// 2 input unusable.
int run_convert_command(const ConvertCommandOptions& options);

}  // namespace echoslice::cli
