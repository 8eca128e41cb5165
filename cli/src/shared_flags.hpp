#pragma once
// Options more than one command takes: how recordings are opened (calibration, dB range,
// sonar pixels), the output bitmap format, and the filter's parameters.

#include <optional>
#include <string>

#include "echoslice/filter/streamline_filter.hpp"
#include "echoslice/io/recordings/recording.hpp"
#include "echoslice/io/survey/scan_files.hpp"

namespace CLI {
class App;
}

namespace echoslice::cli {

inline constexpr const char* kInputHelp =
    "Survey directory, PLUS sequence (.mha, .mhd, .nrrd) or Kongsberg .kmall (with its "
    ".kmwcd beside it)";

struct RecordingFlags {
  std::string calibration;
  std::string db_range;
  std::string sonar_pixels = "u8";
};
void add_recording_flags(CLI::App& command, RecordingFlags& flags);
// False (with the reason on stderr) when a flag's value is unusable.
bool apply_recording_flags(const RecordingFlags& flags, io::RecordingOptions& options,
                           const char* command);

// --bitmap png | tif | exr; none given: by pixel format.
void add_bitmap_flag(CLI::App& command, std::string& bitmap);
std::optional<io::BitmapFormat> bitmap_format_flag(const std::string& bitmap);

// Parameters shared by `filter` and `bench filter` (docs/filtering.md).
void add_filter_params(CLI::App& command, filter::StreamlineFilterParams& params);

}  // namespace echoslice::cli
