#include "echoslice/io/core/scan_queue.hpp"

#include <utility>

#include "echoslice/io/core/assert.hpp"

namespace echoslice::io {

ScanQueue::ScanQueue(std::size_t capacity) : capacity_(capacity) {
  ECHOSLICE_ASSERT(capacity_ > 0, "a queue holds at least one scan");
}

bool ScanQueue::has_room() const {
  // With superseding, a queue holding `keep` scans can always take one more: its oldest
  // then has `keep` behind it.
  return scans_.size() < capacity_ || (keep_ > 0 && scans_.size() >= keep_);
}

void ScanQueue::enqueue(Scan&& scan) {
  if (keep_ > 0) {
    if (!admit_(scan)) return;  // refused: reported by the rule, never queued
    while (!scans_.empty() && scans_.size() >= keep_) {
      scans_.pop_front();
      ++superseded_;
    }
  }
  scans_.push_back(std::move(scan));
  not_empty_.notify_one();
}

bool ScanQueue::push(Scan&& scan, std::stop_token stop) {
  std::unique_lock lock(mutex_);
  if (!not_full_.wait(lock, stop, [&] { return closed_ || has_room(); })) return false;
  if (closed_) return false;
  enqueue(std::move(scan));
  return true;
}

PushResult ScanQueue::try_push_for(Scan&& scan, std::chrono::milliseconds timeout) {
  std::unique_lock lock(mutex_);
  if (!not_full_.wait_for(lock, timeout, [&] { return closed_ || has_room(); })) {
    return PushResult::Full;
  }
  if (closed_) return PushResult::Closed;
  enqueue(std::move(scan));
  return PushResult::Pushed;
}

void ScanQueue::supersede_beyond(std::size_t keep, std::function<bool(const Scan&)> admit) {
  ECHOSLICE_ASSERT(keep > 0 && admit, "superseding needs a store size and its admission rule");
  std::lock_guard lock(mutex_);
  // Scans queued before the rule was in force were not admitted by it: none may be.
  ECHOSLICE_ASSERT(scans_.empty(), "superseding is set up before the producers start");
  keep_ = keep;
  admit_ = std::move(admit);
}

void ScanQueue::set_superseding_keep(std::size_t keep) {
  ECHOSLICE_ASSERT(keep > 0, "a store holds at least one scan");
  std::lock_guard lock(mutex_);
  if (keep_ == 0) return;
  keep_ = keep;
  while (scans_.size() > keep_) {
    scans_.pop_front();
    ++superseded_;
  }
  not_full_.notify_all();
}

std::uint64_t ScanQueue::take_superseded() {
  std::lock_guard lock(mutex_);
  return std::exchange(superseded_, 0);
}

std::vector<Scan> ScanQueue::take_all(std::chrono::milliseconds timeout) {
  std::unique_lock lock(mutex_);
  if (scans_.empty() && timeout.count() > 0) {
    not_empty_.wait_for(lock, timeout, [&] { return closed_ || !scans_.empty(); });
  }
  std::vector<Scan> taken(std::make_move_iterator(scans_.begin()),
                          std::make_move_iterator(scans_.end()));
  scans_.clear();
  not_full_.notify_all();
  return taken;
}

void ScanQueue::close() {
  std::lock_guard lock(mutex_);
  closed_ = true;
  not_full_.notify_all();
  not_empty_.notify_all();
}

bool ScanQueue::closed() const {
  std::lock_guard lock(mutex_);
  return closed_;
}

std::size_t ScanQueue::size() const {
  std::lock_guard lock(mutex_);
  return scans_.size();
}

}  // namespace echoslice::io
