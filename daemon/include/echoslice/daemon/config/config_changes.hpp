#pragma once
// What a reloaded configuration changes that a running daemon cannot take (SIGHUP,
// LiveDaemon::reload): sources, [ingest], [daemon], [output], [http], store.time_to_live_s
// and [scan] are set up once at the start. The render settings are not compared: a reload
// applies them.

#include <string>
#include <vector>

#include "echoslice/daemon/config/daemon_config.hpp"

namespace echoslice::daemon {

// The restart-only sections in which `next` differs from `running`, in the order above
// ("[[source]]", "[ingest]", …); empty when a reload can take all of `next`.
std::vector<std::string> restart_only_changes(const DaemonConfig& running,
                                              const DaemonConfig& next);

}  // namespace echoslice::daemon
