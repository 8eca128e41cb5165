#pragma once
// What the configuration does with each key of config_keys.inc: a setter (checks a value and
// applies it) and a getter (the value in force, as JSON: the controls' state, a reload's
// comparison). Declared here from the list, defined in render_keys.cpp and daemon_keys.cpp
// under the key's id, so a key without either does not link.

#include <cstddef>
#include <filesystem>
#include <optional>
#include <string_view>

#include <nlohmann/json.hpp>

#include "config/config_value.hpp"
#include "echoslice/daemon/config/config_keys.hpp"
#include "echoslice/daemon/config/daemon_config.hpp"

namespace echoslice::daemon::config {

template <typename Target>
struct KeyAccess {
  // `base`: the folder relative paths are relative to.
  void (*set)(const ConfigValue& value, const Where& where, Target& target,
              const std::filesystem::path& base);
  nlohmann::json (*get)(const Target& target);
};

#define ECHOSLICE_RENDER_KEY(id, name, reload, control)                                          \
  void set_##id(const ConfigValue&, const Where&, RenderOptions&, const std::filesystem::path&); \
  nlohmann::json get_##id(const RenderOptions&);
#define ECHOSLICE_DAEMON_KEY(id, name, reload)                                                  \
  void set_##id(const ConfigValue&, const Where&, DaemonConfig&, const std::filesystem::path&); \
  nlohmann::json get_##id(const DaemonConfig&);
#include "echoslice/daemon/config/config_keys.inc"

// Indexed as kRenderKeys and kDaemonKeys.
inline constexpr std::array<KeyAccess<RenderOptions>, kRenderKeys.size()> kRenderKeyAccess = {{
#define ECHOSLICE_RENDER_KEY(id, name, reload, control) {&set_##id, &get_##id},
#include "echoslice/daemon/config/config_keys.inc"
}};
inline constexpr std::array<KeyAccess<DaemonConfig>, kDaemonKeys.size()> kDaemonKeyAccess = {{
#define ECHOSLICE_DAEMON_KEY(id, name, reload) {&set_##id, &get_##id},
#include "echoslice/daemon/config/config_keys.inc"
}};

// Shared by the daemon keys and the sources (daemon_keys.cpp): "ADDRESS:PORT" (an IPv6
// address in brackets) and back; a path, "" for none, relative to `base`.
TcpListenSource endpoint(const std::string& value, const Where& where);
std::string endpoint_text(const std::string& address, std::uint16_t port);
std::filesystem::path path_or_none(const ConfigValue& value, const Where& where,
                                   const std::filesystem::path& base);

// The index of `name` in kRenderKeys (kDaemonKeys); none for a name that is not a key.
std::optional<std::size_t> render_key_index(std::string_view name);
std::optional<std::size_t> daemon_key_index(std::string_view name);

}  // namespace echoslice::daemon::config
