#include "toml_document.hpp"

#include <fstream>
#include <sstream>

#include <fmt/format.h>

namespace echoslice::render::detail {

io::Result<std::string> read_text_file(const std::filesystem::path& file, std::string_view what) {
  std::ifstream in(file, std::ios::binary);
  if (!in) return io::Error{fmt::format("{}: cannot open {}", file.string(), what)};
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

io::Result<toml::table> parse_toml(std::string_view text, const std::string& source) {
  try {
    return toml::parse(text, source);
  } catch (const toml::parse_error& error) {
    return io::Error{fmt::format("{}:{}: not valid TOML: {}", source, error.source().begin.line,
                                 error.description())};
  }
}

int line_of(const toml::node* node) {
  return node ? static_cast<int>(node->source().begin.line) : 0;
}

}  // namespace echoslice::render::detail
