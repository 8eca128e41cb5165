// SourceThread (source_thread.hpp), the one way a source runs: stop() ends a push blocked on a
// full queue without closing the queue, runs the wake once in the stopping thread so that a
// blocking system call returns, and joins.

#include "echoslice/io/sources/source_thread.hpp"

#include <atomic>
#include <chrono>
#include <thread>

#include <gtest/gtest.h>
#include <unistd.h>

#include "echoslice/io/core/scan_queue.hpp"

namespace echoslice::io {
namespace {

using namespace std::chrono_literals;

Scan small_scan(std::uint64_t n) {
  Scan scan;
  scan.sequence = n;
  scan.timestamp_s = static_cast<double>(n);
  return scan;
}

TEST(SourceThread, StopEndsAPushBlockedOnAFullQueueAndLeavesTheQueueOpen) {
  ScanQueue queue(1);
  ASSERT_TRUE(queue.push(small_scan(0)));  // full
  std::atomic<bool> handed_over{true};
  std::atomic<bool> entered{false};
  SourceThread thread;
  thread.start([&](std::stop_token stop) {
    entered = true;
    handed_over = queue.push(small_scan(1), stop);  // blocks: the queue is full
  });
  while (!entered) std::this_thread::sleep_for(1ms);
  std::this_thread::sleep_for(20ms);  // into the wait
  thread.stop();
  EXPECT_FALSE(handed_over.load());
  EXPECT_FALSE(queue.closed());  // other sources may share it
  EXPECT_EQ(queue.take_all(0ms).size(), 1u);
}

TEST(SourceThread, TheWakeRunsOnceInTheStoppingThreadAndEndsABlockingCall) {
  int pipe_ends[2];
  ASSERT_EQ(::pipe(pipe_ends), 0);
  std::atomic<int> wakes{0};
  std::atomic<bool> read_returned{false};
  std::thread::id woken_on;
  SourceThread thread;
  thread.start(
      [&](std::stop_token) {
        char byte = 0;
        // A call that only the wake ends: no timeout, no flag looked at.
        [[maybe_unused]] const ssize_t n = ::read(pipe_ends[0], &byte, 1);
        read_returned = true;
      },
      [&] {
        ++wakes;
        woken_on = std::this_thread::get_id();
        const char byte = 1;
        [[maybe_unused]] const ssize_t n = ::write(pipe_ends[1], &byte, 1);
      });
  std::this_thread::sleep_for(20ms);
  EXPECT_FALSE(read_returned.load());
  EXPECT_FALSE(thread.stop_requested());
  thread.stop();
  EXPECT_TRUE(read_returned.load());
  EXPECT_TRUE(thread.stop_requested());
  thread.stop();  // again: nothing more
  EXPECT_EQ(wakes.load(), 1);
  EXPECT_EQ(woken_on, std::this_thread::get_id());
  ::close(pipe_ends[0]);
  ::close(pipe_ends[1]);
}

TEST(SourceThread, AThreadNeverStartedStopsAtOnce) {
  SourceThread thread;
  thread.stop();
  EXPECT_FALSE(thread.stop_requested());
}

}  // namespace
}  // namespace echoslice::io
