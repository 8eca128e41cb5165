#pragma once
// The one way a source runs its thread: a std::jthread whose stop token the body sees, and a
// std::stop_callback on that token that wakes the call the body blocks in.
//
// The body ends its loop once a stop is requested and passes the token to ScanQueue::push, so
// that a push blocked on a full queue (which other sources may share) returns. The wake runs
// once, in the thread that calls stop(), and cancels the blocking call — io_context::stop(), a
// shutdown() of the socket, a write to an eventfd, libusb's interrupt — so that no source has
// a flag of its own or polls one to notice a stop. A body that waits only on the token itself
// (condition_variable_any's stop_token waits) needs no wake.

#include <functional>
#include <optional>
#include <semaphore>
#include <stop_token>
#include <thread>
#include <utility>

namespace echoslice::io {

class SourceThread {
 public:
  SourceThread() = default;
  ~SourceThread() { stop(); }
  SourceThread(const SourceThread&) = delete;
  SourceThread& operator=(const SourceThread&) = delete;

  // Starts body(stop token) on its own thread; wake() runs when stop() is first called. The
  // body begins once the token and the wake are in place: it may ask for token() at once.
  void start(std::function<void(std::stop_token)> body, std::function<void()> wake = {}) {
    thread_ = std::jthread([this, body = std::move(body)](std::stop_token stop) {
      started_.acquire();
      body(std::move(stop));
    });
    token_ = thread_.get_stop_token();
    if (wake) wake_.emplace(token_, std::move(wake));
    started_.release();
  }

  // Requests the stop, which runs the wake here, and waits for the body to return; once.
  void stop() {
    if (!thread_.joinable()) return;
    thread_.request_stop();
    thread_.join();
  }

  // The token stop() stops, for the body's helpers (on the source's thread) and the owner.
  std::stop_token token() const { return token_; }
  bool stop_requested() const { return token_.stop_requested(); }

 private:
  std::jthread thread_;
  // Written before the body begins (started_): the body reads these, never thread_, which
  // the owner's thread is still assigning while the new thread runs.
  std::stop_token token_;
  std::optional<std::stop_callback<std::function<void()>>> wake_;
  std::binary_semaphore started_{0};
};

}  // namespace echoslice::io
