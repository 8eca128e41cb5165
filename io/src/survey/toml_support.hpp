#pragma once
// Shared pieces of the survey TOML files: numbers and unknown keys with located errors, the
// [geometry] table in both directions, number formatting that round-trips.

#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <toml++/toml.h>

#include "echoslice/io/core/result.hpp"
#include "echoslice/io/core/scan_geometry.hpp"
#include "echoslice/io/core/toml_reading.hpp"

namespace echoslice::io::detail {

// Parsing, locations and lines are io/core's (toml_reading.hpp), named here for the readers.
using io::line_of;
using io::location;
using io::parse_toml_file;

// "a table", "an integer", … for messages that say what a value is.
const char* toml_type_name(const toml::node& node);

// An array of numbers (of `size` elements, when given) or an error naming the key, its line
// and what is wrong.
Result<std::vector<double>> number_array(const toml::table& table, std::string_view key,
                                         const std::filesystem::path& file, std::string_view field,
                                         std::optional<std::size_t> size,
                                         std::string_view accepted);

// A number (integer or float) or an error naming the key, its line and its actual type.
Result<double> number_at(const toml::table& table, std::string_view key,
                         const std::filesystem::path& file, std::string_view field,
                         std::string_view accepted);

// Keys of `table` outside `known`, as warnings "file:line: unknown key 'x' in [t] (...)".
void warn_unknown_keys(const toml::table& table, std::initializer_list<std::string_view> known,
                       const std::filesystem::path& file, std::string_view table_name,
                       std::vector<std::string>& warnings);

// Parses a [geometry] table; `lines` receives the line of each key ("geometry.range_stop_m").
Result<ScanGeometry> parse_geometry(const toml::table& table, const std::filesystem::path& file,
                                    std::map<std::string, int>& lines,
                                    std::vector<std::string>& warnings);

// Shortest text that reads back as the same double, always in TOML float syntax.
std::string toml_float(double value);
// A float32 as the shortest text that reads back as the same float32.
std::string toml_float(float value);
std::string toml_string(std::string_view value);
// "[geometry]\n..." ready to append to a file.
std::string format_geometry(const ScanGeometry& geometry);

// Writes `contents` to `file` through `file`.partial and a rename.
Status write_text_file_atomically(const std::filesystem::path& file, const std::string& contents);

}  // namespace echoslice::io::detail
