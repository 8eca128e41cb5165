#include "scan_file_rejection.hpp"

#include "survey/bitmap_file.hpp"
#include "survey/toml_support.hpp"

namespace echoslice::io::detail {

std::variant<ScanRead, Rejected> read_scan_pair(const ScanFilePair& files,
                                                const SurveyManifest& manifest,
                                                const ValidationLimits& limits) {
  auto read = read_scan_files(files, manifest, limits);
  if (read) return std::move(read.value());
  // read_scan_files says what failed but not whether a file failed to read; finding out reads
  // the files again, which only rejected scans pay for.
  const bool unreadable = !files.header || !files.bitmap || !parse_toml_file(*files.header).ok() ||
                          !read_bitmap(*files.bitmap).ok();
  return Rejected{unreadable ? FrameRejection::Unreadable : FrameRejection::InvalidScan,
                  read.error().message};
}

}  // namespace echoslice::io::detail
