#include "echoslice/io/scan_queue.hpp"

#include "echoslice/io/assert.hpp"

namespace echoslice::io {

ScanQueue::ScanQueue(std::size_t capacity) : capacity_(capacity) {
  ECHOSLICE_ASSERT(capacity_ > 0, "a queue holds at least one scan");
}

bool ScanQueue::push(Scan&& scan) {
  std::unique_lock lock(mutex_);
  not_full_.wait(lock, [&] { return closed_ || scans_.size() < capacity_; });
  if (closed_) return false;
  scans_.push_back(std::move(scan));
  not_empty_.notify_one();
  return true;
}

PushResult ScanQueue::try_push_for(Scan&& scan, std::chrono::milliseconds timeout) {
  std::unique_lock lock(mutex_);
  if (!not_full_.wait_for(lock, timeout, [&] { return closed_ || scans_.size() < capacity_; })) {
    return PushResult::Full;
  }
  if (closed_) return PushResult::Closed;
  scans_.push_back(std::move(scan));
  not_empty_.notify_one();
  return PushResult::Pushed;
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
