#include "echoslice/daemon/pipeline/latest_frame.hpp"

namespace echoslice::daemon {

void LatestFrame::publish(std::shared_ptr<const Frame> frame) {
  {
    std::lock_guard lock(mutex_);
    frame_ = std::move(frame);
  }
  published_.notify_all();
}

std::shared_ptr<const Frame> LatestFrame::wait_newer(std::uint64_t after,
                                                     std::chrono::milliseconds timeout) {
  std::unique_lock lock(mutex_);
  published_.wait_for(lock, timeout, [&] { return closed_ || (frame_ && frame_->number > after); });
  if (closed_ || !frame_ || frame_->number <= after) return nullptr;
  return frame_;
}

std::shared_ptr<const Frame> LatestFrame::latest() const {
  std::lock_guard lock(mutex_);
  return frame_;
}

void LatestFrame::close() {
  {
    std::lock_guard lock(mutex_);
    closed_ = true;
  }
  published_.notify_all();
}

}  // namespace echoslice::daemon
