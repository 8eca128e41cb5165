#pragma once
// A survey directory that an acquisition is writing, as a live source (docs/formats.md,
// "Watched directories"): DIR/scans is watched with inotify, and each scan is read once both
// its header and its bitmap are complete (closed after writing, or renamed into place), then
// handed to a ScanQueue in the order the scans complete. A scan that fails to read or
// validate is reported and counted, and read again when one of its files is rewritten.
// stop() never closes the queue: several sources may share it.

#include <filesystem>
#include <functional>
#include <memory>
#include <string>

#include "echoslice/io/core/scan_queue.hpp"
#include "echoslice/io/core/scan_validator.hpp"
#include "echoslice/io/sources/scan_source.hpp"
#include "echoslice/io/wire/wire_protocol.hpp"

namespace echoslice::io {

struct WatchedDirectoryOptions {
  // Scans already complete at start are read first, in file-number order; otherwise they are
  // passed over and only scans completed later are read.
  bool ingest_existing = true;
  ValidationLimits limits;
};

class WatchedDirectorySource final : public ScanSource {
 public:
  // Watches `survey_dir` (survey.toml, optional until it is written) and `survey_dir`/scans.
  // Throws std::runtime_error naming the path when either directory is missing, survey.toml
  // is present but unusable, or inotify cannot watch them (start-up errors).
  WatchedDirectorySource(const std::filesystem::path& survey_dir, ScanQueue& queue,
                         WatchedDirectoryOptions options = {},
                         std::function<void(const Rejected&)> on_rejected = {});
  ~WatchedDirectorySource();  // stops and joins the watching thread
  WatchedDirectorySource(const WatchedDirectorySource&) = delete;
  WatchedDirectorySource& operator=(const WatchedDirectorySource&) = delete;

  std::string description() const override;  // "watch /data/live"
  // connections: 1 (the directory watched); bytes: pixel bytes handed over.
  const SourceCounters& counters() const override;
  // Returns within a few tens of milliseconds, even while the queue is full; the scan being
  // handed over then is dropped (not counted as accepted).
  void stop() override;
  bool running() const override;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace echoslice::io
