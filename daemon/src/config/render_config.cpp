#include "echoslice/daemon/config/render_config.hpp"

#include <algorithm>
#include <cmath>
#include <optional>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <toml++/toml.h>

#include "config/key_access.hpp"
#include "echoslice/io/core/assert.hpp"

namespace echoslice::daemon {

namespace {

using namespace config;

// In alphabetical order, the easier to scan for a near miss.
std::string known_keys_of(std::string_view section) {
  std::vector<std::string_view> names;
  for (const ConfigKey& key : kRenderKeys) {
    if (section.empty() || section_of(key.name) == section) names.push_back(key.name);
  }
  std::sort(names.begin(), names.end());
  return fmt::format("{}", fmt::join(names, ", "));
}

// "[render], [camera], …" in the list's order.
std::string render_sections() {
  std::string sections;
  std::string_view last;
  for (const ConfigKey& key : kRenderKeys) {
    if (section_of(key.name) == last) continue;
    last = section_of(key.name);
    sections += fmt::format("{}[{}]", sections.empty() ? "" : ", ", last);
  }
  return sections;
}

void apply(const std::string& key, const ConfigValue& value, const Where& where,
           RenderOptions& options, const std::filesystem::path& base) {
  const auto index = render_key_index(key);
  if (!index) {
    const std::string known = known_keys_of(section_of(key));
    fail(where, fmt::format("unknown key (known: {})", known.empty() ? known_keys_of("") : known));
  }
  kRenderKeyAccess[*index].set(value, where, options, base);
}

}  // namespace

bool is_daemon_section(std::string_view section) {
  if (section == "source") return true;  // [[source]] tables (daemon_config.cpp)
  return std::any_of(kDaemonKeys.begin(), kDaemonKeys.end(),
                     [&](const ConfigKey& key) { return section_of(key.name) == section; });
}

void apply_render_config_file(const std::filesystem::path& file, RenderOptions& options) {
  auto parsed = io::parse_toml_file(file);
  if (!parsed) throw ConfigError(parsed.error().message);
  const toml::table& table = parsed.value();
  const std::filesystem::path base = file.parent_path();
  for (const auto& [section, node] : table) {
    if (is_daemon_section(section.str())) continue;  // the daemon's
    const toml::table* keys = node.as_table();
    if (keys == nullptr) {
      fail({file.string(), static_cast<int>(node.source().begin.line), std::string(section.str())},
           fmt::format("must be a section ({})", render_sections()));
    }
    for (const auto& [key, value] : *keys) {
      const std::string full = fmt::format("{}.{}", section.str(), key.str());
      apply(full, value, {file.string(), static_cast<int>(value.source().begin.line), full},
            options, base);
    }
  }
}

void apply_render_override(std::string_view assignment, RenderOptions& options) {
  const auto equals = assignment.find('=');
  if (equals == std::string_view::npos || equals == 0) {
    throw ConfigError(fmt::format("--set {}: expected section.key=value", assignment));
  }
  apply_render_value("--set", assignment.substr(0, equals), assignment.substr(equals + 1), options);
}

void apply_render_value(std::string_view source, std::string_view key, std::string_view toml_value,
                        RenderOptions& options) {
  const std::string name(key);
  const std::string value(toml_value);
  const Where where{std::string(source), std::nullopt, name};
  const toml::table parsed = parse_assigned_value(value);
  apply(name, *parsed.get("value"), where, options, std::filesystem::current_path());
}

nlohmann::json render_key_value(std::string_view key, const RenderOptions& options) {
  const auto index = render_key_index(key);
  ECHOSLICE_ASSERT(index.has_value(), "render_key_value of a name that is not a render key");
  return kRenderKeyAccess[*index].get(options);
}

void apply_render_json_value(std::string_view source, std::string_view key,
                             const nlohmann::json& value, RenderOptions& options) {
  const std::string name(key);
  apply(name, value, {std::string(source), std::nullopt, name}, options,
        std::filesystem::current_path());
}

}  // namespace echoslice::daemon
