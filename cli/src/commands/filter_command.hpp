#pragma once
// `echoslice filter`: a recording's scans through the lowest-variance streamline filter
// (docs/filtering.md), written as a survey directory.

#include <filesystem>
#include <optional>

#include "echoslice/filter/streamline_filter.hpp"
#include "echoslice/io/recordings/recording.hpp"
#include "echoslice/io/survey/scan_files.hpp"

namespace echoslice::cli {

struct FilterCommandOptions {
  std::filesystem::path input;
  std::filesystem::path output;
  io::RecordingOptions recording;
  filter::StreamlineFilterParams params;
  std::optional<io::BitmapFormat> bitmap_format;
  bool overwrite = false;
  // The 3D variant: the recording is a stack of parallel, equally spaced scans (a sweep
  // exported as a volume), filtered as one volume; steps in voxels or in metres.
  bool volume = false;
  bool physical_spacing = false;
};

// Exit status: 0 every scan filtered and written; 1 some scans skipped (listed), parameters
// unusable or writing failed; 2 input unusable.
int run_filter_command(const FilterCommandOptions& options);

}  // namespace echoslice::cli
