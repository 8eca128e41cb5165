#pragma once
// The bounded hand-over from IO threads to the render thread. A full queue blocks the
// producer (so a TCP sender is slowed, not dropped: valid scans are never lost silently);
// the consumer takes everything queued at once, so when it lags it skips frames, not scans.
// In front of a store of n scans it can also supersede (supersede_beyond): a queued scan
// with n scans behind it that the store will take would be evicted by them before any frame
// could show it, so it is let go at once and counted, and a consumer busy with a long frame
// holds no producer back.

#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <functional>
#include <mutex>
#include <stop_token>
#include <vector>

#include "echoslice/io/core/scan.hpp"

namespace echoslice::io {

enum class PushResult { Pushed, Full, Closed };

class ScanQueue {
 public:
  explicit ScanQueue(std::size_t capacity);

  // Blocks while the queue is full; false (the scan not taken) once closed, or once `stop`
  // is requested: a producer stops without closing a queue that other producers share.
  bool push(Scan&& scan, std::stop_token stop = {});
  // Like push, but waits at most `timeout` for room: a producer that must stay stoppable
  // (several sources share one queue, so stopping one cannot close it) retries in slices.
  // Unless Pushed, `scan` is left untouched.
  PushResult try_push_for(Scan&& scan, std::chrono::milliseconds timeout);
  // Everything queued, oldest first; waits up to `timeout` for the first scan.
  std::vector<Scan> take_all(std::chrono::milliseconds timeout = std::chrono::milliseconds(0));
  // Superseding, for a consumer that puts every scan it takes into a store of `keep` scans
  // (1 ≤ keep ≤ capacity() for it to take effect; beyond, a full queue blocks as without it).
  // `admit` is the store's admission rule, applied to each pushed scan in push order under the
  // queue's lock (so it may keep state, as a time order does): a scan it refuses is not queued (the
  // rule reports it), so every queued scan is one the store will take, and a scan with `keep`
  // queued behind it is superseded: released and counted (take_superseded) as stored and evicted
  // unseen.
  void supersede_beyond(std::size_t keep, std::function<bool(const Scan&)> admit);
  // A store whose capacity changed (the consumer's own set_capacity).
  void set_superseding_keep(std::size_t keep);
  // Scans superseded since the last call.
  std::uint64_t take_superseded();
  // Wakes and refuses producers; what is queued can still be taken.
  void close();
  std::size_t size() const;
  bool closed() const;
  std::size_t capacity() const { return capacity_; }

 private:
  const std::size_t capacity_;
  mutable std::mutex mutex_;
  std::condition_variable_any not_full_;  // _any: a wait a stop request ends
  std::condition_variable not_empty_;
  std::deque<Scan> scans_;
  bool closed_ = false;
  std::size_t keep_ = 0;  // 0: no superseding
  std::function<bool(const Scan&)> admit_;
  std::uint64_t superseded_ = 0;
  // Under the lock, with room: queues the scan (with superseding on, if the rule admits it,
  // letting go of the oldest that then has `keep` behind it).
  void enqueue(Scan&& scan);
  bool has_room() const;
};

}  // namespace echoslice::io
