#pragma once
// Reading a recorded survey directory: DIR/survey.toml and DIR/scans/.

#include <cstddef>
#include <filesystem>
#include <functional>
#include <stop_token>
#include <string>
#include <vector>

#include "echoslice/io/core/result.hpp"
#include "echoslice/io/survey/scan_files.hpp"
#include "echoslice/io/survey/survey_manifest.hpp"

namespace echoslice::io {

// Lists the survey's scans without reading them; each scan is read on demand, so replay and
// summaries stream through surveys larger than memory.
class SurveyReader {
 public:
  // Fails only when the directory or its survey.toml is unusable.
  static Result<SurveyReader> open(const std::filesystem::path& survey_dir,
                                   ValidationLimits limits = {});

  const std::filesystem::path& directory() const { return directory_; }
  const SurveyManifest& manifest() const { return manifest_; }
  // Scan numbers in increasing order, including incomplete pairs (reported when read).
  const std::vector<ScanFilePair>& entries() const { return entries_; }
  // Survey-level notes: ignored files, unknown manifest keys.
  const std::vector<std::string>& warnings() const { return warnings_; }

  Result<ScanRead> read(std::size_t index) const;

 private:
  std::filesystem::path directory_;
  SurveyManifest manifest_;
  std::vector<ScanFilePair> entries_;
  std::vector<std::string> warnings_;
  ValidationLimits limits_;
};

// Lists DIR/scans: files named NNNNNN.toml and NNNNNN.<png|tif|tiff|exr> grouped by number.
// Other files are reported in `warnings`; temporary files of a writer in progress
// (`*.partial.*`) and hidden files are passed over silently.
Result<std::vector<ScanFilePair>> list_scan_files(const std::filesystem::path& scans_dir,
                                                  std::vector<std::string>& warnings);

struct SurveyReadReport {
  std::size_t accepted = 0;
  std::size_t skipped = 0;
  std::vector<std::string> problems;  // one per skipped scan: file, line, field, value
  std::vector<std::string> warnings;  // survey-level and per-scan notes, none fatal
};

// Reads every scan in file-number order, skipping (and reporting) bad ones and those that
// break the TimestampOrder policy; each accepted scan goes to `on_scan`, and `on_progress`
// hears the number of entries done after each one; `stop` ends the pass before the next.
SurveyReadReport read_scans(const SurveyReader& reader, const std::function<void(Scan&&)>& on_scan,
                            const std::function<void(std::size_t)>& on_progress = {},
                            std::stop_token stop = {});

struct LoadedSurvey {
  SurveyManifest manifest;
  std::vector<Scan> scans;            // in file-number order, timestamps increasing
  std::vector<std::string> problems;  // one per skipped scan: file, line, field, value
  std::vector<std::string> warnings;  // not fatal for any scan
  std::size_t skipped = 0;
};

// Reads every scan; bad ones are reported, counted and skipped, the rest load. Timestamps
// follow the TimestampOrder policy.
Result<LoadedSurvey> load_survey(const std::filesystem::path& survey_dir,
                                 const ValidationLimits& limits = {});

}  // namespace echoslice::io
