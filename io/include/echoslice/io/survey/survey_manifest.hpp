#pragma once
// survey.toml: the survey-level file of a recorded survey directory (docs/formats.md).

#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "echoslice/io/core/result.hpp"
#include "echoslice/io/core/scan_geometry.hpp"
#include "echoslice/io/core/scan_metadata.hpp"

namespace echoslice::io {

struct SurveyManifest {
  int format_version = 1;
  std::string name;
  std::string description;
  // Geometry of every scan whose header has no [geometry] table.
  std::optional<ScanGeometry> default_geometry;
  // Metadata of every scan whose header has no [metadata] table (none: unknown).
  std::optional<ScanMetadata> default_metadata;
  // Free-form provenance, written as the [source] table (e.g. the synthesizer's settings).
  std::map<std::string, std::string> source;

  // Where the manifest was read from, and the line of each geometry key, so that a scan
  // that inherits a bad default is reported at the line that set it.
  std::filesystem::path path;
  std::map<std::string, int> geometry_lines;
};

inline constexpr int kSurveyFormatVersion = 1;

// Reads DIR/survey.toml. Warnings (unknown keys) are appended to `warnings`.
Result<SurveyManifest> read_survey_manifest(const std::filesystem::path& survey_dir,
                                            std::vector<std::string>& warnings);
Status write_survey_manifest(const std::filesystem::path& survey_dir,
                             const SurveyManifest& manifest);

}  // namespace echoslice::io
