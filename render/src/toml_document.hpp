#pragma once
// Reading the TOML files users write (transfer functions, shadow transfer functions): the
// text of a file, and its parse, with errors that name the file and line.

#include <filesystem>
#include <string>
#include <string_view>

#include <toml++/toml.h>

#include "echoslice/io/core/result.hpp"

namespace echoslice::render::detail {

// `what` names the file's kind in the error ("transfer function").
io::Result<std::string> read_text_file(const std::filesystem::path& file, std::string_view what);
io::Result<toml::table> parse_toml(std::string_view text, const std::string& source);
// The line a node starts on, 0 for none.
int line_of(const toml::node* node);

}  // namespace echoslice::render::detail
