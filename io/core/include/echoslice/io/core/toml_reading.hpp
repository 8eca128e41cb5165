#pragma once
// Reading the TOML files users write — survey headers, transfer functions, configuration —
// one way: parsing whose errors are values naming the file and line, the line a value is on,
// and numbers read whichever way they were written.

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

#include <toml++/toml.h>

#include "echoslice/io/core/result.hpp"

namespace echoslice::io {

// "source:line: ", or "source: " without a line.
std::string location(std::string_view source, std::optional<int> line);
inline std::string location(const std::string& source, std::optional<int> line) {
  return location(std::string_view(source), line);
}
inline std::string location(const std::filesystem::path& file, std::optional<int> line) {
  return location(std::string_view(file.native()), line);
}
// The line a value starts on; none for no value or one without a position.
std::optional<int> line_of(const toml::node& node);
std::optional<int> line_of(const toml::node* node);

// A TOML number as a double. toml++'s value<double>() gives nothing for an integer that a
// double cannot hold exactly (beyond 2^53), and .value() on that threw
// std::bad_optional_access out of the configuration and survey-header readers (found by
// fuzz_daemon_config: `tilt = 8666660000000000000`). An integer written where a real number
// belongs is taken as the nearest double; the callers' range checks then judge it.
double toml_number(const toml::node& node);

// `text` parsed; `source` names it in errors ("file:line: not valid TOML: …").
Result<toml::table> parse_toml(std::string_view text, std::string_view source);
Result<toml::table> parse_toml_file(const std::filesystem::path& file);
// A whole file's text; `what` names the file's kind in the error ("transfer function").
Result<std::string> read_text_file(const std::filesystem::path& file, std::string_view what);

}  // namespace echoslice::io
