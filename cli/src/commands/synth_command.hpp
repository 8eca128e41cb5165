#pragma once
// `echoslice synth`: writes a synthetic survey directory.

#include <filesystem>
#include <optional>

#include "echoslice/io/survey/scan_files.hpp"
#include "echoslice/io/synthetic/synthetic_survey.hpp"

namespace echoslice::cli {

struct SynthCommandOptions {
  std::filesystem::path output;
  io::SyntheticOptions synthetic;
  std::optional<io::BitmapFormat> bitmap_format;
  bool overwrite = false;
  bool ground_truth = true;
};

// Returns the process exit status: 0 written, 1 failed (message on stderr).
int run_synth_command(const SynthCommandOptions& options);

}  // namespace echoslice::cli
