#include "echoslice/io/net/accept_failures.hpp"

#include <cerrno>

#include <fmt/format.h>

namespace echoslice::io {

std::optional<std::uint64_t> ThrottledCount::add(Clock::time_point now) {
  ++unreported_;
  if (last_line_ && now - *last_line_ < interval_) return std::nullopt;
  last_line_ = now;
  const std::uint64_t count = unreported_;
  unreported_ = 0;
  return count;
}

std::uint64_t ThrottledCount::take_unreported() {
  const std::uint64_t count = unreported_;
  unreported_ = 0;
  return count;
}

AcceptFailures::AcceptFailures(std::string listener, AcceptPolicy policy,
                               std::function<void(const std::string&)> log)
    : listener_(std::move(listener)),
      policy_(policy),
      log_(std::move(log)),
      lines_(policy.log_interval) {}

bool AcceptFailures::descriptors_exhausted(int error) {
  return error == EMFILE || error == ENFILE || error == ENOBUFS || error == ENOMEM;
}

AcceptFailures::Clock::duration AcceptFailures::failed(int error, const std::string& message,
                                                       Clock::time_point now) {
  ++failures_;
  ++failing_since_recovery_;
  const bool exhausted = descriptors_exhausted(error);
  if (const auto count = lines_.add(now); count && log_) {
    log_(fmt::format("{}: accept failed: {} ({} time{} since the last report){}", listener_,
                     message, *count, *count == 1 ? "" : "s",
                     exhausted ? fmt::format("; pausing {} ms between tries, connections open are "
                                             "served meanwhile",
                                             policy_.pause.count())
                               : ""));
  }
  if (!exhausted) return Clock::duration::zero();
  return policy_.pause;
}

void AcceptFailures::accepted() {
  if (failing_since_recovery_ == 0) return;
  if (log_) {
    log_(fmt::format("{}: accepting again after {} failed accept{}", listener_,
                     failing_since_recovery_, failing_since_recovery_ == 1 ? "" : "s"));
  }
  failing_since_recovery_ = 0;
  lines_.take_unreported();
}

}  // namespace echoslice::io
