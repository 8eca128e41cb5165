#pragma once
// The bounded hand-over from IO threads to the render thread. A full queue blocks the
// producer (so a TCP sender is slowed, not dropped: valid scans are never lost silently);
// the consumer takes everything queued at once, so when it lags it skips frames, not scans.

#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <deque>
#include <mutex>
#include <vector>

#include "echoslice/io/scan.hpp"

namespace echoslice::io {

enum class PushResult { Pushed, Full, Closed };

class ScanQueue {
 public:
  explicit ScanQueue(std::size_t capacity);

  // Blocks while the queue is full; false (the scan not taken) once closed.
  bool push(Scan&& scan);
  // Like push, but waits at most `timeout` for room: a producer that must stay stoppable
  // (several sources share one queue, so stopping one cannot close it) retries in slices.
  // Unless Pushed, `scan` is left untouched.
  PushResult try_push_for(Scan&& scan, std::chrono::milliseconds timeout);
  // Everything queued, oldest first; waits up to `timeout` for the first scan.
  std::vector<Scan> take_all(std::chrono::milliseconds timeout = std::chrono::milliseconds(0));
  // Wakes and refuses producers; what is queued can still be taken.
  void close();
  std::size_t size() const;
  bool closed() const;
  std::size_t capacity() const { return capacity_; }

 private:
  const std::size_t capacity_;
  mutable std::mutex mutex_;
  std::condition_variable not_full_;
  std::condition_variable not_empty_;
  std::deque<Scan> scans_;
  bool closed_ = false;
};

}  // namespace echoslice::io
