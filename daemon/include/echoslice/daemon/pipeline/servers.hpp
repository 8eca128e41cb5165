#pragma once
// The daemon's servers, built around a running LiveDaemon from its configuration: the raw
// frame stream ([output] frame_stream) and HTTP ([http]: frames, status, controls, the browser
// viewer). echosliced's main builds them and hands them to the daemon (LiveDaemon::serve), so
// the pipeline does not depend on who reads its frames; a bench or a test builds its own.

#include <memory>

#include "echoslice/daemon/pipeline/live_daemon.hpp"
#include "echoslice/daemon/serve/frame_stream_server.hpp"
#include "echoslice/daemon/serve/http_server.hpp"

namespace echoslice::daemon {

// Builds the servers `daemon`'s configuration enables and hands them to it. Throws
// std::runtime_error for a server that cannot start (an address taken), naming its key.
void start_servers(LiveDaemon& daemon);

}  // namespace echoslice::daemon
