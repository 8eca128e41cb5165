#include "echoslice/io/survey/scan_files.hpp"

#include <cmath>

#include <fmt/format.h>

#include "bitmap_file.hpp"
#include "echoslice/io/core/toml_reading.hpp"
#include "metadata_table.hpp"
#include "toml_support.hpp"

namespace echoslice::io {

namespace {

using detail::line_of;
using detail::location;

Result<std::uint32_t> unsigned_at(const toml::table& table, std::string_view key,
                                  const std::filesystem::path& file, std::string_view field) {
  const toml::node* node = table.get(key);
  if (node == nullptr || !node->is_integer() || *node->value<std::int64_t>() < 0 ||
      *node->value<std::int64_t>() > std::numeric_limits<std::uint32_t>::max()) {
    return Error{fmt::format("{}{} must be a non-negative integer",
                             location(file, node ? line_of(*node) : line_of(table)), field)};
  }
  return static_cast<std::uint32_t>(*node->value<std::int64_t>());
}

// Where a validation problem's field is written: the header, or survey.toml for an
// inherited geometry, or the bitmap for pixel properties.
std::string where(const ScanProblem& problem, const toml::table& header, const ScanFilePair& files,
                  const SurveyManifest& manifest, bool geometry_inherited) {
  const std::filesystem::path& header_path = *files.header;
  if (problem.field == "width" || problem.field == "height" || problem.field == "pixels" ||
      problem.field == "pixel_format") {
    return location(*files.bitmap, std::nullopt);
  }
  if (problem.field.starts_with("geometry.")) {
    if (geometry_inherited) {
      auto it = manifest.geometry_lines.find(problem.field);
      return location(manifest.path, it == manifest.geometry_lines.end()
                                         ? std::nullopt
                                         : std::optional<int>(it->second));
    }
    const std::string key = problem.field.substr(std::string("geometry.").size());
    const toml::node* node = header.at_path("geometry." + key).node();
    return location(header_path, node ? line_of(*node) : std::nullopt);
  }
  const toml::node* node = header.at_path(problem.field).node();
  return location(header_path, node ? line_of(*node) : std::nullopt);
}

}  // namespace

const char* extension(BitmapFormat format) {
  switch (format) {
    case BitmapFormat::Png:
      return ".png";
    case BitmapFormat::Tiff:
      return ".tif";
    case BitmapFormat::Exr:
      return ".exr";
  }
  return "";
}

BitmapFormat default_bitmap_format(PixelFormat pixel_format) {
  return pixel_format == PixelFormat::F32 ? BitmapFormat::Exr : BitmapFormat::Png;
}

std::string scan_file_stem(std::uint64_t number) { return fmt::format("{:06}", number); }

Result<ScanRead> read_scan_files(const ScanFilePair& files, const SurveyManifest& manifest,
                                 const ValidationLimits& limits) {
  if (!files.header) {
    return Error{fmt::format("{}: no header {}.toml beside it (every bitmap needs one)",
                             files.bitmap->string(), scan_file_stem(files.number))};
  }
  if (!files.bitmap) {
    return Error{fmt::format("{}: no bitmap {}.png, .tif or .exr beside it", files.header->string(),
                             scan_file_stem(files.number))};
  }
  if (!files.extra_bitmaps.empty()) {
    return Error{fmt::format(
        "{}: more than one bitmap for scan {} ({} and {})", files.header->string(), files.number,
        files.bitmap->filename().string(), files.extra_bitmaps.front().filename().string())};
  }
  const std::filesystem::path& file = *files.header;
  auto parsed = detail::parse_toml_file(file);
  if (!parsed) return parsed.error();
  const toml::table& header = parsed.value();

  ScanRead read;
  Scan& scan = read.scan;
  detail::warn_unknown_keys(header,
                            {"timestamp", "pose", "sequence", "width", "height", "geometry",
                             "valid_extent", "metadata", "bottom_range_m"},
                            file, "the scan header", read.warnings);

  auto timestamp = detail::number_at(header, "timestamp", file, "timestamp", "a number of seconds");
  if (!timestamp) return timestamp.error();
  scan.timestamp_s = timestamp.value();

  const toml::node* pose_node = header.get("pose");
  if (pose_node == nullptr) {
    return Error{
        fmt::format("{}pose is missing (16 numbers, row-major, image plane metres → "
                    "world metres)",
                    location(file, std::nullopt))};
  }
  const toml::array* pose = pose_node->as_array();
  if (pose == nullptr || pose->size() != 16) {
    return Error{fmt::format("{}pose has {} (must be 16 numbers, row-major)",
                             location(file, line_of(*pose_node)),
                             pose ? fmt::format("{} elements", pose->size()) : "no array")};
  }
  for (int i = 0; i < 16; ++i) {
    const toml::node* element = pose->get(static_cast<std::size_t>(i));
    if (element == nullptr || !element->is_number()) {
      return Error{fmt::format("{}pose[{}] is not a number",
                               location(file, element ? line_of(*element) : line_of(*pose_node)),
                               i)};
    }
    set_pose_element(scan.pose, i, toml_number(*element));
  }

  scan.sequence = files.number;
  if (header.contains("sequence")) {
    const toml::node* node = header.get("sequence");
    if (!node->is_integer() || *node->value<std::int64_t>() < 0) {
      return Error{
          fmt::format("{}sequence must be a non-negative integer", location(file, line_of(*node)))};
    }
    scan.sequence = static_cast<std::uint64_t>(*node->value<std::int64_t>());
  }

  bool geometry_inherited = false;
  if (const toml::node* node = header.get("geometry")) {
    if (!node->is_table()) {
      return Error{
          fmt::format("{}geometry must be a table ([geometry])", location(file, line_of(*node)))};
    }
    std::map<std::string, int> lines;
    auto geometry = detail::parse_geometry(*node->as_table(), file, lines, read.warnings);
    if (!geometry) return geometry.error();
    scan.geometry = geometry.value();
  } else if (manifest.default_geometry) {
    scan.geometry = *manifest.default_geometry;
    geometry_inherited = true;
  } else {
    return Error{fmt::format("{}no geometry: neither this header nor {} has a [geometry] table",
                             location(file, std::nullopt), manifest.path.string())};
  }

  // A header's own [metadata] replaces survey.toml's as a whole, as [geometry] does.
  if (const toml::node* node = header.get("metadata")) {
    if (!node->is_table()) {
      return Error{
          fmt::format("{}metadata must be a table ([metadata])", location(file, line_of(*node)))};
    }
    auto metadata = detail::parse_metadata(*node->as_table(), file, read.warnings);
    if (!metadata) return metadata.error();
    scan.metadata = metadata.value();
  } else {
    scan.metadata = manifest.default_metadata.value_or(ScanMetadata{});
  }

  if (const toml::node* node = header.get("valid_extent")) {
    const toml::table* table = node->as_table();
    if (table == nullptr) {
      return Error{fmt::format("{}valid_extent must be a table with x, y, width, height",
                               location(file, line_of(*node)))};
    }
    PixelRect rect;
    for (auto [key, target] :
         {std::pair{"x", &rect.x}, std::pair{"y", &rect.y}, std::pair{"width", &rect.width},
          std::pair{"height", &rect.height}}) {
      auto value = unsigned_at(*table, key, file, fmt::format("valid_extent.{}", key));
      if (!value) return value.error();
      *target = value.value();
    }
    scan.valid_extent = rect;
  }

  // One range per column (validate_scan checks the count against the bitmap's width).
  if (header.contains("bottom_range_m")) {
    auto ranges = detail::number_array(header, "bottom_range_m", file, "bottom_range_m",
                                       std::nullopt, "metres per column, nan for none");
    if (!ranges) return ranges.error();
    scan.bottom_range_m.assign(ranges->begin(), ranges->end());
  }

  auto bitmap = detail::read_bitmap(*files.bitmap);
  if (!bitmap) return bitmap.error();
  scan.width = bitmap->width;
  scan.height = bitmap->height;
  scan.pixel_format = bitmap->pixel_format;
  scan.pixels = std::move(bitmap->pixels);

  for (auto [key, actual] : {std::pair{"width", scan.width}, std::pair{"height", scan.height}}) {
    if (header.contains(key)) {
      auto stated = unsigned_at(header, key, file, key);
      if (!stated) return stated.error();
      if (stated.value() != actual) {
        return Error{fmt::format("{}{} is {} but the bitmap {} is {} pixels {}",
                                 location(file, line_of(*header.get(key))), key, stated.value(),
                                 files.bitmap->filename().string(), actual,
                                 std::string_view(key) == "width" ? "wide" : "high")};
      }
    }
  }

  const auto problems = validate_scan(scan, limits);
  if (!problems.empty()) {
    std::string message;
    for (const ScanProblem& problem : problems) {
      if (!message.empty()) message += "\n";
      message += where(problem, header, files, manifest, geometry_inherited) + problem.message;
    }
    return Error{message};
  }
  return read;
}

Status write_scan_files(const std::filesystem::path& survey_dir, std::uint64_t number,
                        const Scan& scan, const SurveyManifest& manifest,
                        std::optional<BitmapFormat> bitmap_format) {
  const BitmapFormat format = bitmap_format.value_or(default_bitmap_format(scan.pixel_format));
  if (format == BitmapFormat::Png && scan.pixel_format == PixelFormat::F32) {
    return Error{fmt::format("scan {}: PNG cannot hold f32 pixels (use .exr or .tif)", number)};
  }
  const std::filesystem::path scans = survey_dir / "scans";
  const std::string stem = scan_file_stem(number);
  const std::filesystem::path bitmap_path = scans / (stem + extension(format));
  if (Status written = detail::write_bitmap(bitmap_path, scan.width, scan.height, scan.pixel_format,
                                            scan.pixels);
      !written) {
    return written;
  }

  std::string out = fmt::format("# {} — scan {} of {}\n", stem + ".toml", scan.sequence,
                                manifest.name.empty() ? "a survey" : manifest.name);
  out += fmt::format("sequence = {}\n", scan.sequence);
  out += fmt::format("timestamp = {}  # seconds\n", detail::toml_float(scan.timestamp_s));
  out += "# row-major, image plane (metres) → world (metres), world z up\npose = [\n";
  for (int row = 0; row < 4; ++row) {
    out += "  ";
    for (int column = 0; column < 4; ++column) {
      out += fmt::format("{}, ", detail::toml_float(pose_element(scan.pose, row * 4 + column)));
    }
    out.pop_back();
    out += "\n";
  }
  out += "]\n";
  out += fmt::format("width = {}\nheight = {}\n", scan.width, scan.height);
  if (scan.valid_extent) {
    const PixelRect& r = *scan.valid_extent;
    out += fmt::format("valid_extent = {{ x = {}, y = {}, width = {}, height = {} }}\n", r.x, r.y,
                       r.width, r.height);
  }
  if (!scan.bottom_range_m.empty()) {
    out += "# the sounder's bottom per column, metres along the beam; nan: none in that beam\n";
    out += "bottom_range_m = [";
    for (std::size_t c = 0; c < scan.bottom_range_m.size(); ++c) {
      out += (c == 0 ? "" : ", ") + detail::toml_float(scan.bottom_range_m[c]);
    }
    out += "]\n";
  }
  if (!manifest.default_geometry || !(*manifest.default_geometry == scan.geometry)) {
    out += "\n" + detail::format_geometry(scan.geometry);
  }
  if (scan.metadata != manifest.default_metadata.value_or(ScanMetadata{})) {
    out += "\n" + detail::format_metadata(scan.metadata);
  }
  return detail::write_text_file_atomically(scans / (stem + ".toml"), out);
}

}  // namespace echoslice::io
