#include "echoslice/daemon/config/config_changes.hpp"

#include <algorithm>

#include <fmt/format.h>

#include "config/key_access.hpp"

namespace echoslice::daemon {

std::vector<std::string> restart_only_changes(const DaemonConfig& running,
                                              const DaemonConfig& next) {
  std::vector<std::string> changed;
  const auto sources_of = [](const DaemonConfig& c) {
    std::vector<std::string> ids;
    for (const SourceConfig& s : c.sources) ids.push_back(s.identity);
    return ids;
  };
  if (sources_of(running) != sources_of(next)) changed.emplace_back("[[source]]");
  // The daemon's sections are all restart-only but for run_for_s (Once): named by section.
  for (std::size_t i = 0; i < kDaemonKeys.size(); ++i) {
    if (kDaemonKeys[i].reload != KeyReload::Restart) continue;
    const config::KeyAccess<DaemonConfig>& key = config::kDaemonKeyAccess[i];
    const std::string section = fmt::format("[{}]", section_of(kDaemonKeys[i].name));
    if (key.get(running) != key.get(next) &&
        std::find(changed.begin(), changed.end(), section) == changed.end()) {
      changed.push_back(section);
    }
  }
  // Render keys mostly reload; the few that do not are named by key.
  for (std::size_t i = 0; i < kRenderKeys.size(); ++i) {
    if (kRenderKeys[i].reload != KeyReload::Restart) continue;
    const config::KeyAccess<RenderOptions>& key = config::kRenderKeyAccess[i];
    if (key.get(running.render) != key.get(next.render)) {
      changed.emplace_back(kRenderKeys[i].name);
    }
  }
  return changed;
}

}  // namespace echoslice::daemon
