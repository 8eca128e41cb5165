// The survey header readers (docs/formats.md) on arbitrary bytes: survey.toml, then one scan's
// header scans/000000.toml over a fixed, valid 6×4 bitmap, through validation. The input is
// the manifest, a line "#--- scan header", then the scan header (no such line: all manifest,
// and the scan header is the manifest's bytes too, so either reader sees every input).
// Errors are values; a crash is a finding.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>
#include <vector>

#include "echoslice/io/survey/scan_files.hpp"
#include "echoslice/io/survey/survey_manifest.hpp"
#include "fuzz_input_file.hpp"
#include "reference/scan_factory.hpp"

namespace {

constexpr std::string_view kSeparator = "\n#--- scan header\n";

// A survey directory of the fuzzer's own with one valid scan, written once; each input then
// replaces the two headers.
const std::filesystem::path& survey_dir() {
  static const std::filesystem::path dir = [] {
    using namespace echoslice;
    const auto folder = fuzz::scratch_folder() / "survey";
    std::filesystem::create_directories(folder / "scans");
    const io::SurveyManifest manifest;
    ECHOSLICE_ASSERT(io::write_survey_manifest(folder, manifest).ok(),
                     "the fuzzer's survey.toml could not be written");
    ECHOSLICE_ASSERT(io::write_scan_files(folder, 0, testing::make_scan(6, 4, io::PixelFormat::U8),
                                          manifest, io::BitmapFormat::Png)
                         .ok(),
                     "the fuzzer's scan files could not be written");
    return folder;
  }();
  return dir;
}

void write(const std::filesystem::path& file, std::string_view bytes) {
  std::ofstream(file, std::ios::binary | std::ios::trunc)
      .write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace echoslice;
  const std::string_view input(reinterpret_cast<const char*>(data), size);
  const auto cut = input.find(kSeparator);
  const auto manifest_bytes = input.substr(0, cut);
  const auto header_bytes =
      cut == std::string_view::npos ? input : input.substr(cut + kSeparator.size());

  const auto& dir = survey_dir();
  write(dir / "survey.toml", manifest_bytes);
  write(dir / "scans" / "000000.toml", header_bytes);

  std::vector<std::string> warnings;
  auto manifest = io::read_survey_manifest(dir, warnings);
  // A scan header is read against the manifest it came with, or the default one.
  const io::SurveyManifest fallback;
  io::ScanFilePair files;
  files.number = 0;
  files.header = dir / "scans" / "000000.toml";
  files.bitmap = dir / "scans" / "000000.png";
  io::ValidationLimits limits;
  limits.max_width = 2048;
  limits.max_height = 2048;
  (void)io::read_scan_files(files, manifest ? manifest.value() : fallback, limits);
  return 0;
}
