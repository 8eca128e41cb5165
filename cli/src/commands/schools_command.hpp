#pragma once
// `echoslice schools`: the fish schools of a sonar recording (reconstruction/
// school_detection.hpp) as the pings arrive, reported when the recording ends.

#include <filesystem>
#include <optional>

#include "echoslice/io/recordings/recording.hpp"
#include "echoslice/reconstruction/near_field.hpp"
#include "echoslice/reconstruction/school_detection.hpp"
#include "echoslice/reconstruction/seabed.hpp"

namespace echoslice::cli {

struct SchoolsCommandOptions {
  std::filesystem::path input;
  std::optional<std::filesystem::path> json;  // none: a table on stdout
  io::RecordingOptions recording;
  std::optional<double> threshold;  // none: the data's (render::auto_outline_threshold)
  reconstruction::SchoolDetection rule;
  reconstruction::NearField near_field = {reconstruction::NearField::Mode::Saturated};
  reconstruction::Seabed seabed = {reconstruction::Seabed::Mode::Auto, 0.5, {}};
};

// Exit status: 0 every scan used, 1 some skipped or the output unwritable, 2 input unusable.
int run_schools_command(const SchoolsCommandOptions& options);

}  // namespace echoslice::cli
