#include "echoslice/io/survey/survey_reader.hpp"

#include <algorithm>
#include <charconv>
#include <map>
#include <system_error>

#include <fmt/format.h>

#include "echoslice/io/core/timestamp_order.hpp"

namespace echoslice::io {

namespace {

bool is_bitmap_extension(const std::string& ext) {
  return ext == ".png" || ext == ".tif" || ext == ".tiff" || ext == ".exr";
}

std::optional<std::uint64_t> parse_number(const std::string& stem) {
  if (stem.empty() || stem.find_first_not_of("0123456789") != std::string::npos) {
    return std::nullopt;
  }
  std::uint64_t value = 0;
  const auto [end, ec] = std::from_chars(stem.data(), stem.data() + stem.size(), value);
  if (ec != std::errc() || end != stem.data() + stem.size()) return std::nullopt;
  return value;
}

}  // namespace

Result<std::vector<ScanFilePair>> list_scan_files(const std::filesystem::path& scans_dir,
                                                  std::vector<std::string>& warnings) {
  std::error_code ec;
  if (!std::filesystem::is_directory(scans_dir, ec)) {
    return Error{
        fmt::format("{}: no such directory (a survey keeps its scans there)", scans_dir.string())};
  }
  std::map<std::uint64_t, ScanFilePair> pairs;
  std::vector<std::filesystem::path> files;
  for (const auto& entry : std::filesystem::directory_iterator(scans_dir, ec)) {
    files.push_back(entry.path());
  }
  if (ec) return Error{fmt::format("{}: cannot list: {}", scans_dir.string(), ec.message())};
  std::sort(files.begin(), files.end());  // deterministic order for duplicate bitmaps

  for (const auto& path : files) {
    const std::string name = path.filename().string();
    if (name.starts_with(".") || name.find(".partial.") != std::string::npos) continue;
    const std::string ext = path.extension().string();
    const auto number = parse_number(path.stem().string());
    const bool header = ext == ".toml";
    if (!number || !(header || is_bitmap_extension(ext)) ||
        !std::filesystem::is_regular_file(path, ec)) {
      warnings.push_back(
          fmt::format("{}: ignored (scans/ holds NNNNNN.toml headers and "
                      "NNNNNN.png|tif|tiff|exr bitmaps)",
                      path.string()));
      continue;
    }
    ScanFilePair& pair = pairs[*number];
    pair.number = *number;
    if (header) {
      pair.header = path;
    } else if (!pair.bitmap) {
      pair.bitmap = path;
    } else {
      pair.extra_bitmaps.push_back(path);
    }
  }
  std::vector<ScanFilePair> entries;
  entries.reserve(pairs.size());
  for (auto& [number, pair] : pairs) entries.push_back(std::move(pair));
  return entries;
}

Result<SurveyReader> SurveyReader::open(const std::filesystem::path& survey_dir,
                                        ValidationLimits limits) {
  std::error_code ec;
  if (!std::filesystem::is_directory(survey_dir, ec)) {
    return Error{
        fmt::format("{}: not a directory (a recorded survey is a directory holding "
                    "survey.toml and scans/)",
                    survey_dir.string())};
  }
  SurveyReader reader;
  reader.directory_ = survey_dir;
  reader.limits_ = limits;
  auto manifest = read_survey_manifest(survey_dir, reader.warnings_);
  if (!manifest) return manifest.error();
  reader.manifest_ = std::move(manifest.value());
  auto entries = list_scan_files(survey_dir / "scans", reader.warnings_);
  if (!entries) return entries.error();
  reader.entries_ = std::move(entries.value());
  return reader;
}

Result<ScanRead> SurveyReader::read(std::size_t index) const {
  ECHOSLICE_ASSERT(index < entries_.size(), "scan index out of range");
  return read_scan_files(entries_[index], manifest_, limits_);
}

SurveyReadReport read_scans(const SurveyReader& reader, const std::function<void(Scan&&)>& on_scan,
                            const std::function<void(std::size_t)>& on_progress,
                            std::stop_token stop) {
  SurveyReadReport report;
  report.warnings = reader.warnings();
  TimestampOrder order;
  for (std::size_t i = 0; i < reader.entries().size(); ++i) {
    if (stop.stop_requested()) break;
    auto read = reader.read(i);
    if (!read) {
      report.problems.push_back(read.error().message);
      ++report.skipped;
    } else if (Status admitted = order.admit(read->scan.sequence, read->scan.timestamp_s);
               !admitted) {
      report.problems.push_back(
          fmt::format("{}: {}", reader.entries()[i].header->string(), admitted.error().message));
      ++report.skipped;
    } else {
      report.warnings.insert(report.warnings.end(), read->warnings.begin(), read->warnings.end());
      ++report.accepted;
      on_scan(std::move(read->scan));
    }
    if (on_progress) on_progress(i + 1);
  }
  return report;
}

Result<LoadedSurvey> load_survey(const std::filesystem::path& survey_dir,
                                 const ValidationLimits& limits) {
  auto reader = SurveyReader::open(survey_dir, limits);
  if (!reader) return reader.error();
  LoadedSurvey survey;
  survey.manifest = reader->manifest();
  SurveyReadReport report =
      read_scans(reader.value(), [&](Scan&& scan) { survey.scans.push_back(std::move(scan)); });
  survey.problems = std::move(report.problems);
  survey.warnings = std::move(report.warnings);
  survey.skipped = report.skipped;
  return survey;
}

}  // namespace echoslice::io
