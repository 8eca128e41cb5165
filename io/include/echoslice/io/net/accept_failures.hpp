#pragma once
// What a listening socket does when accept() fails, shared by every acceptor (the TCP scan
// source, HTTP, the frame stream). With descriptors exhausted (EMFILE, ENFILE) or kernel
// memory short (ENOBUFS, ENOMEM) the connection stays in the backlog and the socket stays
// readable, so accepting again at once spins a core: the acceptor pauses before the next
// try instead, keeps serving the connections it has, and takes the backlog again when
// descriptors free up. Other errors (a connection reset before it was taken) are retried at
// once. Log lines are throttled: one per interval, with the count since the last.

#include <chrono>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>

namespace echoslice::io {

struct AcceptPolicy {
  std::chrono::milliseconds pause{100};           // before the next accept after exhaustion
  std::chrono::milliseconds log_interval{10000};  // at most one line per interval
};

// Counts events and says when a line is due: the first at once, then one per interval with
// the count since the last line.
class ThrottledCount {
 public:
  using Clock = std::chrono::steady_clock;
  explicit ThrottledCount(std::chrono::milliseconds interval) : interval_(interval) {}
  // One event at `now`: the events to report (this one included) if a line is due.
  std::optional<std::uint64_t> add(Clock::time_point now);
  // Events not reported yet (a last line when the condition ends).
  std::uint64_t take_unreported();

 private:
  std::chrono::milliseconds interval_;
  std::optional<Clock::time_point> last_line_;
  std::uint64_t unreported_ = 0;
};

class AcceptFailures {
 public:
  using Clock = std::chrono::steady_clock;
  // `listener` names the socket in log lines ("tcp listen 127.0.0.1:5600"); `log` takes them.
  AcceptFailures(std::string listener, AcceptPolicy policy,
                 std::function<void(const std::string&)> log);

  // A failed accept with errno `error` (`message`: its text): how long to wait before the
  // next accept (zero: at once).
  Clock::duration failed(int error, const std::string& message, Clock::time_point now);
  // A connection taken: after failures, says once that accepting works again.
  void accepted();

  std::uint64_t failures() const { return failures_; }
  static bool descriptors_exhausted(int error);

 private:
  std::string listener_;
  AcceptPolicy policy_;
  std::function<void(const std::string&)> log_;
  ThrottledCount lines_;
  std::uint64_t failures_ = 0;
  std::uint64_t failing_since_recovery_ = 0;
};

}  // namespace echoslice::io
