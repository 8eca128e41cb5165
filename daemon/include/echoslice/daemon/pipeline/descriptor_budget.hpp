#pragma once
// The file descriptors a configuration may need at once — every listening source's, the HTTP
// server's and the frame stream's connection limits, and a reserve for everything else — set
// against the process's RLIMIT_NOFILE at start-up: the soft limit is raised towards the hard
// one where the configuration needs it, and a configuration that cannot fit is refused,
// rather than found out when descriptors run out under load.

#include <cstdint>
#include <string>

#include "echoslice/daemon/config/daemon_config.hpp"

namespace echoslice::daemon {

// Files, the GL context, event descriptors, sockets of the sources that do not listen, logs.
inline constexpr std::uint64_t kReservedDescriptors = 128;

struct DescriptorBudget {
  std::uint64_t needed = 0;
  std::string breakdown;  // "tcp listen 127.0.0.1:5600 65 (source.max_connections = 64) + …"
};

DescriptorBudget descriptor_budget(const DaemonConfig& config);

struct DescriptorLimit {
  std::uint64_t soft = 0;
  std::uint64_t hard = 0;
};

// What the start-up log says; throws std::runtime_error naming the limits and the keys when
// `budget` cannot fit under `limit.hard`. Raises the soft limit to `budget.needed` when it
// must (and may), and returns the limit in force.
DescriptorLimit fit_descriptor_limit(const DescriptorBudget& budget);

}  // namespace echoslice::daemon
