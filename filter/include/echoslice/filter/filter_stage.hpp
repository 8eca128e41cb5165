#pragma once
// The live filter stage (issue 11): between a source and the render thread's queue. The source
// hands its scans to the stage's own bounded queue; the stage's thread filters each scan
// (StreamlineFilter, its rows split among `params.threads` workers) and hands it on in
// arrival order. A full output queue holds the stage, and so the source: nothing is dropped.

#include <atomic>
#include <cstdint>
#include <thread>

#include "echoslice/filter/streamline_filter.hpp"
#include "echoslice/io/core/scan_queue.hpp"

namespace echoslice::filter {

class FilterStage {
 public:
  FilterStage(const StreamlineFilterParams& params, io::ScanQueue& output,
              std::size_t input_capacity = 8);
  ~FilterStage();  // stops
  FilterStage(const FilterStage&) = delete;
  FilterStage& operator=(const FilterStage&) = delete;

  // Where the source hands its scans.
  io::ScanQueue& input() { return input_; }
  // Closes the input (a blocked source returns) and ends the thread once the scans taken are
  // handed on or the output closes. Idempotent.
  void stop();

  std::uint64_t filtered() const { return filtered_.load(); }
  // Mean time to filter one scan, milliseconds (0 before the first).
  double mean_filter_ms() const;

 private:
  void run();

  StreamlineFilter filter_;
  io::ScanQueue input_;
  io::ScanQueue& output_;
  std::atomic<std::uint64_t> filtered_{0};
  std::atomic<std::uint64_t> filter_ns_{0};
  std::thread thread_;
};

}  // namespace echoslice::filter
