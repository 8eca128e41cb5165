#include "echoslice/io/sources/synthetic_source.hpp"

#include <fmt/format.h>

#include "echoslice/io/core/assert.hpp"

namespace echoslice::io {

namespace {

SyntheticOptions survey_options(const SyntheticSourceOptions& options) {
  SyntheticOptions survey;
  survey.kind = options.kind;
  survey.pings = options.scans_per_lap;
  survey.seed = options.seed;
  survey.track =
      options.kind == SyntheticKind::Sonar ? SyntheticTrack::Loop : SyntheticTrack::Straight;
  // The ME70 keeps its fan vertical against roll and pitch; the circle then reads clearly.
  survey.stabilised = true;
  return survey;
}

}  // namespace

std::uint32_t synthetic_lap_index(SyntheticKind kind, std::uint32_t scans_per_lap,
                                  std::uint64_t k) {
  ECHOSLICE_ASSERT(scans_per_lap > 0, "a lap holds at least one scan");
  if (kind == SyntheticKind::Sonar || scans_per_lap == 1) {
    return static_cast<std::uint32_t>(k % scans_per_lap);
  }
  const std::uint64_t period = 2ull * (scans_per_lap - 1);
  const std::uint64_t phase = k % period;
  return static_cast<std::uint32_t>(phase < scans_per_lap ? phase : period - phase);
}

SyntheticScans::SyntheticScans(const SyntheticSourceOptions& options)
    : options_(options), survey_(survey_options(options)) {
  ECHOSLICE_ASSERT(options.scans_per_lap >= 2, "a lap holds at least two scans");
  const Scan first = survey_.scan(0);
  const Scan last = survey_.scan(options.scans_per_lap - 1);
  first_timestamp_s_ = first.timestamp_s;
  const double own_rate =
      static_cast<double>(options.scans_per_lap - 1) / (last.timestamp_s - first.timestamp_s);
  rate_hz_ = options.rate_hz.value_or(own_rate);
  ECHOSLICE_ASSERT(rate_hz_ > 0.0, "a synthetic source needs a positive rate");
}

Scan SyntheticScans::scan(std::uint64_t k) const {
  Scan scan = survey_.scan(synthetic_lap_index(options_.kind, options_.scans_per_lap, k));
  // Live time: the survey's clock runs on at the source's rate, lap after lap.
  scan.sequence = k;
  scan.timestamp_s = first_timestamp_s_ + static_cast<double>(k) / rate_hz_;
  return scan;
}

SyntheticSource::SyntheticSource(const SyntheticSourceOptions& options, ScanQueue& queue)
    : options_(options), scans_(options), queue_(queue) {
  thread_.start([this](std::stop_token stop) { run(stop); });
}

SyntheticSource::~SyntheticSource() { stop(); }

std::string SyntheticSource::description() const {
  return fmt::format("synthetic {} at {:.3g} scans/s ({} a lap, seed {})", to_string(options_.kind),
                     scans_.rate_hz(), options_.scans_per_lap, options_.seed);
}

void SyntheticSource::stop() { thread_.stop(); }

void SyntheticSource::run(std::stop_token stop) {
  counters_.connections.fetch_add(1);
  const auto start = std::chrono::steady_clock::now();
  for (std::uint64_t k = 0; !options_.count || k < *options_.count; ++k) {
    const auto due =
        start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                    std::chrono::duration<double>(static_cast<double>(k) / scans_.rate_hz()));
    {
      std::unique_lock lock(mutex_);
      wake_.wait_until(lock, stop, due, [] { return false; });  // until due, or stopped
      if (stop.stop_requested()) break;
    }
    Scan scan = scans_.scan(k);
    const auto bytes = scan.pixels.size();
    counters_.accepted.fetch_add(1);  // counted before the hand-over, as every source does
    if (!queue_.push(std::move(scan), stop)) {
      counters_.accepted.fetch_sub(1);  // the queue closed: shutting down
      break;
    }
    counters_.bytes.fetch_add(bytes);
  }
  finished_.store(true);
}

}  // namespace echoslice::io
