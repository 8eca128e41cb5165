#pragma once
// Writing a recorded survey directory.

#include <cstdint>
#include <filesystem>
#include <optional>

#include "echoslice/io/core/result.hpp"
#include "echoslice/io/survey/scan_files.hpp"
#include "echoslice/io/survey/survey_manifest.hpp"

namespace echoslice::io {

struct SurveyWriterOptions {
  std::optional<BitmapFormat> bitmap_format;  // none: by pixel format
  bool overwrite = false;                     // replace an existing non-empty directory
};

class SurveyWriter {
 public:
  // Creates DIR, DIR/scans and DIR/survey.toml. Refuses a non-empty DIR unless overwrite.
  static Result<SurveyWriter> create(const std::filesystem::path& survey_dir,
                                     SurveyManifest manifest, SurveyWriterOptions options = {});

  // Appends the scan as the next file number (0, 1, ...); its sequence is kept in the header.
  Status write(const Scan& scan);

  const std::filesystem::path& directory() const { return directory_; }
  std::uint64_t written() const { return next_number_; }

 private:
  std::filesystem::path directory_;
  SurveyManifest manifest_;
  SurveyWriterOptions options_;
  std::uint64_t next_number_ = 0;
};

}  // namespace echoslice::io
