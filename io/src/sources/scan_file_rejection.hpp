#pragma once
// Reading one scan's files for a live source (replay, a watched directory), with a failure
// sorted by the rejection reason the source counts.

#include <variant>

#include "echoslice/io/survey/scan_files.hpp"
#include "echoslice/io/wire/wire_protocol.hpp"

namespace echoslice::io::detail {

// read_scan_files, with a failure as a Rejected: Unreadable when a file is missing or does not
// read (TOML syntax, bitmap decoding, pixel type), InvalidScan when both read but the scan
// fails its checks (pose, geometry, sizes). The message names the file.
std::variant<ScanRead, Rejected> read_scan_pair(const ScanFilePair& files,
                                                const SurveyManifest& manifest,
                                                const ValidationLimits& limits);

}  // namespace echoslice::io::detail
