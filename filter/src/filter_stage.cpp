#include "echoslice/filter/filter_stage.hpp"

#include <chrono>

namespace echoslice::filter {

FilterStage::FilterStage(const StreamlineFilterParams& params, io::ScanQueue& output,
                         std::size_t input_capacity)
    : filter_(params), input_(input_capacity), output_(output) {
  thread_ = std::thread([this] { run(); });
}

FilterStage::~FilterStage() { stop(); }

void FilterStage::stop() {
  input_.close();
  if (thread_.joinable()) thread_.join();
}

double FilterStage::mean_filter_ms() const {
  const std::uint64_t count = filtered_.load();
  return count == 0 ? 0.0
                    : 1e-6 * static_cast<double>(filter_ns_.load()) / static_cast<double>(count);
}

void FilterStage::run() {
  for (;;) {
    std::vector<io::Scan> scans = input_.take_all(std::chrono::milliseconds(100));
    if (scans.empty() && input_.closed()) return;
    for (io::Scan& scan : scans) {
      const auto begin = std::chrono::steady_clock::now();
      io::Scan filtered = filter_.apply(scan);
      filter_ns_.fetch_add(
          static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(
                                         std::chrono::steady_clock::now() - begin)
                                         .count()));
      filtered_.fetch_add(1);
      if (!output_.push(std::move(filtered))) return;  // the output closed: shutting down
    }
  }
}

}  // namespace echoslice::filter
