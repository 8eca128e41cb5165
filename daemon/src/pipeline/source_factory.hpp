#pragma once
// Builds the configured sources (daemon_config.hpp's SourceConfig) on the shared queue.

#include <functional>
#include <memory>

#include "echoslice/daemon/config/daemon_config.hpp"
#include "echoslice/io/core/scan_queue.hpp"
#include "echoslice/io/sources/scan_source.hpp"

namespace echoslice::daemon {

using RejectionReport = std::function<void(const std::string& source, const io::Rejected&)>;

// Throws std::runtime_error (a start-up error) naming the source's configuration origin.
std::unique_ptr<io::ScanSource> make_source(const SourceConfig& source, const DaemonConfig& config,
                                            io::ScanQueue& queue, const RejectionReport& report);

}  // namespace echoslice::daemon
