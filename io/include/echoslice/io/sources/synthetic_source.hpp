#pragma once
// A live synthetic source: the built-in default of the daemon when no source is configured.
// It hands over the scans of a synthetic survey at a ping rate, forever: a sonar vessel
// circles (the Loop track closes on itself, so lap after lap the track has no jump), an
// ultrasound probe sweeps back and forth over its phantom. Timestamps and sequence numbers
// keep increasing across laps, as the store expects of a live stream.

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <optional>

#include "echoslice/io/core/scan_queue.hpp"
#include "echoslice/io/sources/scan_source.hpp"
#include "echoslice/io/sources/source_thread.hpp"
#include "echoslice/io/synthetic/synthetic_survey.hpp"

namespace echoslice::io {

struct SyntheticSourceOptions {
  SyntheticKind kind = SyntheticKind::Sonar;
  std::uint32_t scans_per_lap = 240;  // the survey's length: one circle, or one sweep
  std::uint64_t seed = 1;
  std::optional<double> rate_hz;       // none: the survey's own ping or frame rate
  std::optional<std::uint64_t> count;  // stop after this many scans; none: forever
};

// The index into the survey of live scan k: cyclic for the closed sonar circle, there and
// back again (0 … n−1, n−2 … 1, 0 …) for the ultrasound sweep.
std::uint32_t synthetic_lap_index(SyntheticKind kind, std::uint32_t scans_per_lap, std::uint64_t k);

// The live scans of a synthetic source, without the source: scan k as the source hands it
// over (its survey index, sequence k, the survey's clock running on at the rate), so that a
// benchmark can render again what a daemon rendered.
class SyntheticScans {
 public:
  explicit SyntheticScans(const SyntheticSourceOptions& options);
  Scan scan(std::uint64_t k) const;
  double rate_hz() const { return rate_hz_; }
  double first_timestamp_s() const { return first_timestamp_s_; }

 private:
  SyntheticSourceOptions options_;
  SyntheticSurvey survey_;
  double rate_hz_ = 1.0;
  double first_timestamp_s_ = 0.0;
};

class SyntheticSource final : public ScanSource {
 public:
  SyntheticSource(const SyntheticSourceOptions& options, ScanQueue& queue);
  ~SyntheticSource() override;
  SyntheticSource(const SyntheticSource&) = delete;
  SyntheticSource& operator=(const SyntheticSource&) = delete;

  std::string description() const override;
  const SourceCounters& counters() const override { return counters_; }
  void stop() override;
  bool running() const override { return !finished_.load(); }

  double rate_hz() const { return scans_.rate_hz(); }

 private:
  void run(std::stop_token stop);

  SyntheticSourceOptions options_;
  SyntheticScans scans_;
  ScanQueue& queue_;
  SourceCounters counters_;
  std::mutex mutex_;
  std::condition_variable_any wake_;  // waits for a scan's time; its stop_token wait ends at stop()
  std::atomic<bool> finished_{false};
  SourceThread thread_;
};

}  // namespace echoslice::io
