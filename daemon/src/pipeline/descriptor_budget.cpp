#include "echoslice/daemon/pipeline/descriptor_budget.hpp"

#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <variant>

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <sys/resource.h>

namespace echoslice::daemon {

DescriptorBudget descriptor_budget(const DaemonConfig& config) {
  DescriptorBudget budget;
  const auto add = [&](std::uint64_t count, const std::string& what) {
    budget.needed += count;
    budget.breakdown += fmt::format("{}{} {}", budget.breakdown.empty() ? "" : " + ", count, what);
  };
  for (const SourceConfig& source : config.sources) {
    if (const auto* tcp = std::get_if<TcpListenSource>(&source.settings)) {
      // A connection over the limit is closed as it is accepted: one descriptor for a moment.
      add(std::uint64_t{tcp->options.max_connections} + 2,
          fmt::format("for tcp listen {}:{} (source.max_connections = {} at {})", tcp->address,
                      tcp->port, tcp->options.max_connections, source.origin));
    }
  }
  if (config.http.enabled) {
    // Clients, and as many refusals (503) being written: beyond them a connection is closed.
    add(2 * std::uint64_t{config.http.max_clients} + 1,
        fmt::format("for http (2 × http.max_clients = {})", config.http.max_clients));
  }
  if (config.frame_stream.enabled) {
    add(2 * std::uint64_t{config.frame_stream.max_clients} + 1,
        fmt::format("for the frame stream (2 × output.frame_stream_max_clients = {})",
                    config.frame_stream.max_clients));
  }
  add(kReservedDescriptors, "reserved (files, GL, sockets of other sources, logs)");
  return budget;
}

DescriptorLimit fit_descriptor_limit(const DescriptorBudget& budget) {
  rlimit limit{};
  if (::getrlimit(RLIMIT_NOFILE, &limit) != 0) {
    spdlog::warn("descriptors: cannot read RLIMIT_NOFILE ({}); the configuration needs up to {}",
                 std::strerror(errno), budget.needed);
    return {};
  }
  const auto shown = [](rlim_t value) {
    return value == RLIM_INFINITY ? std::string("unlimited") : fmt::format("{}", value);
  };
  if (limit.rlim_max != RLIM_INFINITY && budget.needed > limit.rlim_max) {
    throw std::runtime_error(fmt::format(
        "descriptors: the configuration may need {} open at once ({}), over this process's "
        "limit of {} (RLIMIT_NOFILE, hard {}): lower the connection limits or raise the limit "
        "(LimitNOFILE= in the systemd unit, ulimit -n)",
        budget.needed, budget.breakdown, shown(limit.rlim_cur), shown(limit.rlim_max)));
  }
  if (limit.rlim_cur != RLIM_INFINITY && budget.needed > limit.rlim_cur) {
    const rlim_t before = limit.rlim_cur;
    limit.rlim_cur = budget.needed;
    if (::setrlimit(RLIMIT_NOFILE, &limit) != 0) {
      throw std::runtime_error(fmt::format(
          "descriptors: the configuration may need {} open at once ({}), over this process's "
          "soft limit of {}, which it cannot raise ({})",
          budget.needed, budget.breakdown, before, std::strerror(errno)));
    }
    spdlog::info("descriptors: soft limit raised from {} to {} (hard {}) for {} ({})", before,
                 shown(limit.rlim_cur), shown(limit.rlim_max), budget.needed, budget.breakdown);
  } else {
    spdlog::info("descriptors: limit {} (hard {}); the configuration needs up to {} ({})",
                 shown(limit.rlim_cur), shown(limit.rlim_max), budget.needed, budget.breakdown);
  }
  return {static_cast<std::uint64_t>(limit.rlim_cur), static_cast<std::uint64_t>(limit.rlim_max)};
}

}  // namespace echoslice::daemon
