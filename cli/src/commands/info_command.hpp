#pragma once
// `echoslice info`: what a recording (a survey, a PLUS sequence, a KMALL pair) holds and what
// is wrong with it.

#include <filesystem>

#include "echoslice/io/core/scan_validator.hpp"
#include "echoslice/io/recordings/recording.hpp"

namespace echoslice::cli {

struct InfoCommandOptions {
  std::filesystem::path input;
  io::ValidationLimits limits;
  io::RecordingOptions recording;  // calibration, dB range (its limits: `limits`)
  bool json = false;
};

// Exit status: 0 every scan valid, 1 some scans skipped (listed), 2 input unusable.
int run_info_command(const InfoCommandOptions& options);

}  // namespace echoslice::cli
