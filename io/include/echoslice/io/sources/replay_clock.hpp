#pragma once
// The arithmetic of replaying a recording at its recorded pace, without threads or sleeping,
// so that it can be tested exactly: when each scan is due, and how a looping replay shifts
// its passes.

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <optional>

#include "echoslice/io/core/scan.hpp"

namespace echoslice::io {

// Scan k is due (t_k − t_0) / speed after the first one, as `echoslice send` paces it.
class ReplayClock {
 public:
  using Clock = std::chrono::steady_clock;
  // speed > 0: times the recorded pace; 0: every scan is due at once.
  explicit ReplayClock(double speed);

  // When a scan stamped `timestamp_s` is due. The first call anchors the clock: that scan
  // is due at `now`. A replay that falls behind (a full queue) is not re-anchored, so it
  // catches up rather than drifting from the recorded pace.
  Clock::time_point due(double timestamp_s, Clock::time_point now);
  double speed() const { return speed_; }

 private:
  double speed_;
  std::optional<double> first_timestamp_s_;
  Clock::time_point start_;
};

// A looping replay must keep timestamps and sequence numbers increasing across passes: the
// store takes scans in time order only, and pairing joins each scan to the one before it.
// Pass p (0 = the first) adds p · (duration + one mean scan interval) to timestamps and
// p · (last − first sequence + 1) to sequence numbers, so pass p + 1 starts one mean interval
// after pass p ends.
class ReplayLoop {
 public:
  // Each scan handed over in the first pass, unshifted, in order.
  void observe(const Scan& scan);
  // Shifts a scan of pass `pass` (its unshifted values as recorded).
  void shift(Scan& scan, std::uint64_t pass) const;

  std::size_t scans() const { return scans_; }
  // Duration + mean interval; 1 s for a recording of one scan (it has no interval).
  double period_s() const;
  std::uint64_t sequence_period() const;

 private:
  std::size_t scans_ = 0;
  double first_timestamp_s_ = 0.0;
  double last_timestamp_s_ = 0.0;
  std::uint64_t min_sequence_ = 0;
  std::uint64_t max_sequence_ = 0;
};

}  // namespace echoslice::io
