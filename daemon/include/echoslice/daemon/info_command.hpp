#pragma once
// `echoslice info`: what a survey holds and what is wrong with it.

#include <filesystem>

#include "echoslice/io/scan_validator.hpp"

namespace echoslice::daemon {

struct InfoCommandOptions {
  std::filesystem::path input;
  io::ValidationLimits limits;
  bool json = false;
};

// Exit status: 0 every scan valid, 1 some scans skipped (listed), 2 input unusable.
int run_info_command(const InfoCommandOptions& options);

}  // namespace echoslice::daemon
