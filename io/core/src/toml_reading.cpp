#include "echoslice/io/core/toml_reading.hpp"

#include <fstream>
#include <sstream>
#include <system_error>

#include <fmt/format.h>

#include "echoslice/io/core/assert.hpp"

namespace echoslice::io {

std::string location(std::string_view source, std::optional<int> line) {
  if (line) return fmt::format("{}:{}: ", source, *line);
  return fmt::format("{}: ", source);
}

std::optional<int> line_of(const toml::node& node) {
  const auto line = node.source().begin.line;
  if (line == 0) return std::nullopt;
  return static_cast<int>(line);
}

std::optional<int> line_of(const toml::node* node) {
  if (node == nullptr) return std::nullopt;
  return line_of(*node);
}

double toml_number(const toml::node& node) {
  if (const auto* integer = node.as_integer()) return static_cast<double>(integer->get());
  const auto* real = node.as_floating_point();
  ECHOSLICE_ASSERT(real != nullptr, "toml_number of a node that is not a number");
  return real->get();
}

Result<toml::table> parse_toml(std::string_view text, std::string_view source) {
  try {
    return toml::parse(text, source);
  } catch (const toml::parse_error& error) {
    return Error{fmt::format("{}:{}: not valid TOML: {}", source, error.source().begin.line,
                             error.description())};
  }
}

Result<toml::table> parse_toml_file(const std::filesystem::path& file) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(file, ec)) {
    return Error{fmt::format("{}: no such file", file.string())};
  }
  try {
    return toml::parse_file(file.string());
  } catch (const toml::parse_error& error) {
    return Error{fmt::format("{}:{}: not valid TOML: {}", file.string(), error.source().begin.line,
                             error.description())};
  }
}

Result<std::string> read_text_file(const std::filesystem::path& file, std::string_view what) {
  std::ifstream in(file, std::ios::binary);
  if (!in) return Error{fmt::format("{}: cannot open {}", file.string(), what)};
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

}  // namespace echoslice::io
