#pragma once
// The [metadata] table of survey.toml and of a scan header (docs/formats.md, "Metadata"): what
// the scans are and what their intensities mean, read with located errors and written back so
// that it reads the same.

#include <filesystem>
#include <string>
#include <vector>

#include <toml++/toml.h>

#include "echoslice/io/core/result.hpp"
#include "echoslice/io/core/scan_metadata.hpp"

namespace echoslice::io::detail {

// Parses a [metadata] table; unknown keys are appended to `warnings`.
Result<ScanMetadata> parse_metadata(const toml::table& table, const std::filesystem::path& file,
                                    std::vector<std::string>& warnings);

// "[metadata]\n..." ready to append to a file.
std::string format_metadata(const ScanMetadata& metadata);

}  // namespace echoslice::io::detail
