#pragma once
// Configuration of `echoslice render` (and later of the daemon): TOML files and
// `--set section.key=value` overrides onto RenderOptions. config/echoslice.toml
// documents every key. Errors are exceptions (configuration is a start-up matter) whose
// message names the file or override, the line, the key and what is accepted.

#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "echoslice/daemon/config/render_options.hpp"

namespace echoslice::daemon {

class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The sections only the daemon reads (daemon_config.hpp; config_keys.inc, and [[source]]): one
// file configures both, so `echoslice render --config` passes over them.
bool is_daemon_section(std::string_view section);

// Applies the keys of a configuration file; relative paths in it are relative to its folder.
void apply_render_config_file(const std::filesystem::path& file, RenderOptions& options);
// Applies one `section.key=value` override; the value is TOML (`8`, `0.5`, `"alpha"`,
// `[0, 0, 1]`; a bare word is taken as a string).
void apply_render_override(std::string_view assignment, RenderOptions& options);
// Applies one key's TOML value (`40`, `"overwrite"`, `[0, 0, 1]`; a bare word is a string);
// errors start with `source`. Relative paths are relative to the working folder.
void apply_render_value(std::string_view source, std::string_view key, std::string_view toml_value,
                        RenderOptions& options);
// The same for a JSON value, taken as it is typed (the control API: `source` "control").
void apply_render_json_value(std::string_view source, std::string_view key,
                             const nlohmann::json& value, RenderOptions& options);
// A render key's value in `options`, as JSON (none: null); `key` must be one of kRenderKeys.
nlohmann::json render_key_value(std::string_view key, const RenderOptions& options);

}  // namespace echoslice::daemon
