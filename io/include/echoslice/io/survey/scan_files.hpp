#pragma once
// One scan on disk: a header scans/NNNNNN.toml and a bitmap scans/NNNNNN.<png|tif|exr>.
// Readers of whole surveys and of watched directories both go through here.

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "echoslice/io/core/result.hpp"
#include "echoslice/io/core/scan.hpp"
#include "echoslice/io/core/scan_validator.hpp"
#include "echoslice/io/survey/survey_manifest.hpp"

namespace echoslice::io {

enum class BitmapFormat { Png, Tiff, Exr };
const char* extension(BitmapFormat format);  // ".png", ".tif", ".exr"
// PNG for u8 and u16, OpenEXR for f32 (all lossless).
BitmapFormat default_bitmap_format(PixelFormat pixel_format);

// The files found for one scan number; either may be missing.
struct ScanFilePair {
  std::uint64_t number = 0;
  std::optional<std::filesystem::path> header;
  std::optional<std::filesystem::path> bitmap;
  std::vector<std::filesystem::path> extra_bitmaps;  // a second bitmap for the same number
};

struct ScanRead {
  Scan scan;
  std::vector<std::string> warnings;  // e.g. unknown header keys
};

// Reads, parses and validates one scan. The error names the file, line and field.
Result<ScanRead> read_scan_files(const ScanFilePair& files, const SurveyManifest& manifest,
                                 const ValidationLimits& limits = {});

// Writes DIR/scans/NUMBER.<ext> and DIR/scans/NUMBER.toml, each through a temporary name
// and a rename, bitmap first, so that a directory watcher never sees half a scan.
// The [geometry] table is omitted when the scan's geometry equals the manifest's default, the
// [metadata] table when the scan's metadata equals the manifest's (unknown without one).
Status write_scan_files(const std::filesystem::path& survey_dir, std::uint64_t number,
                        const Scan& scan, const SurveyManifest& manifest,
                        std::optional<BitmapFormat> bitmap_format = std::nullopt);

std::string scan_file_stem(std::uint64_t number);  // "000042"

}  // namespace echoslice::io
