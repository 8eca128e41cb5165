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

  // Starts body(stop token) on its own thread; wake() runs when stop() is first called.
  void start(std::function<void(std::stop_token)> body, std::function<void()> wake = {}) {
    thread_ = std::jthread(std::move(body));
    // Registered after the start: stop() is called by the owner, after start() returned.
    if (wake) wake_.emplace(thread_.get_stop_token(), std::move(wake));
  }

  // Requests the stop, which runs the wake here, and waits for the body to return; once.
  void stop() {
    if (!thread_.joinable()) return;
    thread_.request_stop();
    thread_.join();
  }

  // For the body's helpers, on the source's thread: the token stop() stops.
  std::stop_token token() const { return thread_.get_stop_token(); }
  bool stop_requested() const { return thread_.get_stop_token().stop_requested(); }

 private:
  std::jthread thread_;
  std::optional<std::stop_callback<std::function<void()>>> wake_;
};

}  // namespace echoslice::io
