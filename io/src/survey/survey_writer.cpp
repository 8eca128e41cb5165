#include "echoslice/io/survey/survey_writer.hpp"

#include <system_error>

#include <fmt/format.h>

#include "echoslice/io/core/scan_validator.hpp"

namespace echoslice::io {

Result<SurveyWriter> SurveyWriter::create(const std::filesystem::path& survey_dir,
                                          SurveyManifest manifest, SurveyWriterOptions options) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::exists(survey_dir, ec)) {
    if (!fs::is_directory(survey_dir, ec)) {
      return Error{fmt::format("{}: exists and is not a directory", survey_dir.string())};
    }
    if (!fs::is_empty(survey_dir, ec)) {
      if (!options.overwrite) {
        return Error{
            fmt::format("{}: exists and is not empty (choose another directory, or "
                        "overwrite it with --force)",
                        survey_dir.string())};
      }
      // Only what a survey consists of is removed, never unrelated files.
      fs::remove_all(survey_dir / "scans", ec);
      fs::remove(survey_dir / "survey.toml", ec);
      fs::remove(survey_dir / "ground_truth.toml", ec);
    }
  }
  fs::create_directories(survey_dir / "scans", ec);
  if (ec) {
    return Error{fmt::format("{}: cannot create directory: {}", (survey_dir / "scans").string(),
                             ec.message())};
  }
  if (Status written = write_survey_manifest(survey_dir, manifest); !written) {
    return written.error();
  }
  SurveyWriter writer;
  writer.directory_ = survey_dir;
  writer.manifest_ = std::move(manifest);
  writer.options_ = options;
  return writer;
}

Status SurveyWriter::write(const Scan& scan) {
  const auto problems = validate_scan(scan);
  if (!problems.empty()) {
    return Error{fmt::format("scan {} not written: {}", scan.sequence, problems.front().message)};
  }
  Status written =
      write_scan_files(directory_, next_number_, scan, manifest_, options_.bitmap_format);
  if (written) ++next_number_;
  return written;
}

}  // namespace echoslice::io
