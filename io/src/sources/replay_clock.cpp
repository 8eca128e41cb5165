#include "echoslice/io/sources/replay_clock.hpp"

#include <algorithm>
#include <cmath>

#include "echoslice/io/core/assert.hpp"

namespace echoslice::io {

ReplayClock::ReplayClock(double speed) : speed_(speed) {
  ECHOSLICE_ASSERT(std::isfinite(speed) && speed >= 0.0, "a replay speed is finite and >= 0");
}

ReplayClock::Clock::time_point ReplayClock::due(double timestamp_s, Clock::time_point now) {
  if (!first_timestamp_s_) {
    first_timestamp_s_ = timestamp_s;
    start_ = now;
  }
  if (speed_ == 0.0) return now;
  const double after_s = (timestamp_s - *first_timestamp_s_) / speed_;
  return start_ +
         std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(after_s));
}

void ReplayLoop::observe(const Scan& scan) {
  if (scans_ == 0) {
    first_timestamp_s_ = scan.timestamp_s;
    min_sequence_ = max_sequence_ = scan.sequence;
  }
  last_timestamp_s_ = scan.timestamp_s;
  min_sequence_ = std::min(min_sequence_, scan.sequence);
  max_sequence_ = std::max(max_sequence_, scan.sequence);
  ++scans_;
}

double ReplayLoop::period_s() const {
  if (scans_ < 2) return 1.0;
  const double duration_s = last_timestamp_s_ - first_timestamp_s_;
  return duration_s + duration_s / static_cast<double>(scans_ - 1);
}

std::uint64_t ReplayLoop::sequence_period() const { return max_sequence_ - min_sequence_ + 1; }

void ReplayLoop::shift(Scan& scan, std::uint64_t pass) const {
  scan.timestamp_s += static_cast<double>(pass) * period_s();
  scan.sequence += pass * sequence_period();
}

}  // namespace echoslice::io
