#pragma once
// Rows [0, rows) cut into one contiguous range per worker; the caller runs the first.

#include <algorithm>
#include <cstdint>
#include <thread>
#include <vector>

namespace echoslice::filter::detail {

template <class Fn>
void for_row_ranges(std::uint32_t rows, std::uint32_t workers, const Fn& fn) {
  workers = std::clamp(workers, 1u, std::max(rows, 1u));
  if (workers == 1) {
    fn(0u, rows);
    return;
  }
  const auto range_start = [&](std::uint32_t w) {
    return static_cast<std::uint32_t>(std::uint64_t{rows} * w / workers);
  };
  std::vector<std::jthread> threads;
  threads.reserve(workers - 1);
  for (std::uint32_t w = 1; w < workers; ++w) {
    threads.emplace_back(
        [&fn, first = range_start(w), last = range_start(w + 1)] { fn(first, last); });
  }
  fn(range_start(0), range_start(1));
}

}  // namespace echoslice::filter::detail
