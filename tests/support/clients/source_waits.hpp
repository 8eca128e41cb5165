#pragma once
// Waiting on a live source in a test, and collecting its reports: its scans and counters move on
// its own thread, so a test takes what arrives, or polls a condition, up to a deadline (generous: 2
// loaded cores, sanitizers) instead of sleeping a fixed time.

#include <chrono>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

#include "echoslice/io/core/scan_queue.hpp"
#include "echoslice/io/wire/wire_protocol.hpp"

namespace echoslice::testing {

// Takes scans until `count` have arrived or `timeout` passes.
inline std::vector<io::Scan> take(io::ScanQueue& queue, std::size_t count,
                                  std::chrono::milliseconds timeout = std::chrono::seconds(10)) {
  std::vector<io::Scan> scans;
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (scans.size() < count && std::chrono::steady_clock::now() < deadline) {
    for (io::Scan& s : queue.take_all(std::chrono::milliseconds(20))) scans.push_back(std::move(s));
  }
  return scans;
}

// Whether `condition` came to hold within `timeout`.
template <class F>
bool eventually(F&& condition, std::chrono::milliseconds timeout = std::chrono::seconds(10)) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!condition()) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return true;
}

// A source's rejection reports as they arrive from its thread: pass callback() to the source,
// read get() in the test.
struct Reports {
  std::mutex mutex;
  std::vector<io::Rejected> list;
  std::function<void(const io::Rejected&)> callback() {
    return [this](const io::Rejected& r) {
      std::lock_guard lock(mutex);
      list.push_back(r);
    };
  }
  std::vector<io::Rejected> get() {
    std::lock_guard lock(mutex);
    return list;
  }
};

}  // namespace echoslice::testing
