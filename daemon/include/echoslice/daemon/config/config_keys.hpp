#pragma once
// The configuration keys (config_keys.inc, the one list of them): their names as constants
// for the code that speaks of a key (the controls, the viewer), and what each accepts from
// a reload and from the control API.

#include <array>
#include <string_view>

namespace echoslice::daemon {

enum class KeyReload { Live, Restart, Once };
enum class KeyControl { Set, Preset, No };

struct ConfigKey {
  std::string_view name;  // "section.key"
  KeyReload reload;
  KeyControl control;
};

// The name of each key: keys::light_tilt is "light.tilt".
namespace keys {
#define ECHOSLICE_RENDER_KEY(id, name, reload, control) inline constexpr std::string_view id = name;
#define ECHOSLICE_DAEMON_KEY(id, name, reload) inline constexpr std::string_view id = name;
#include "echoslice/daemon/config/config_keys.inc"
}  // namespace keys

// In the list's order; setters and getters (private to the configuration) share it.
inline constexpr std::array kRenderKeys = {
#define ECHOSLICE_RENDER_KEY(id, name, reload, control) \
  ConfigKey{name, KeyReload::reload, KeyControl::control},
#include "echoslice/daemon/config/config_keys.inc"
};
inline constexpr std::array kDaemonKeys = {
#define ECHOSLICE_DAEMON_KEY(id, name, reload) ConfigKey{name, KeyReload::reload, KeyControl::No},
#include "echoslice/daemon/config/config_keys.inc"
};

// The section of a key ("light" of "light.tilt").
constexpr std::string_view section_of(std::string_view key) { return key.substr(0, key.find('.')); }

}  // namespace echoslice::daemon
