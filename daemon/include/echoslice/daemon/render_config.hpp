#pragma once
// Configuration of `echoslice render` (and later of the daemon): TOML files and
// `--set section.key=value` overrides onto RenderCommandOptions. config/echoslice.toml
// documents every key. Errors are exceptions (configuration is a start-up matter) whose
// message names the file or override, the line, the key and what is accepted.

#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "echoslice/daemon/render_command.hpp"

namespace echoslice::daemon {

class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Applies the keys of a configuration file; relative paths in it are relative to its folder.
// Top-level entries named in `other_sections` are left to the caller (the daemon's own).
void apply_render_config_file(const std::filesystem::path& file, RenderCommandOptions& options,
                              const std::vector<std::string>& other_sections = {});
// Applies one `section.key=value` override; the value is TOML (`8`, `0.5`, `"alpha"`,
// `[0, 0, 1]`; a bare word is taken as a string).
void apply_render_override(std::string_view assignment, RenderCommandOptions& options);

}  // namespace echoslice::daemon
