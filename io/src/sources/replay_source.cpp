#include "echoslice/io/sources/replay_source.hpp"

#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <stop_token>
#include <variant>

#include <fmt/format.h>

#include "echoslice/io/core/timestamp_order.hpp"
#include "echoslice/io/sources/replay_clock.hpp"
#include "echoslice/io/sources/source_thread.hpp"
#include "echoslice/io/survey/survey_reader.hpp"
#include "scan_file_rejection.hpp"

namespace echoslice::io {

namespace {

// How long one attempt to hand a scan to a full queue waits before looking at stop(): the
// bound on how long stop() takes while the queue is full.

}  // namespace

struct ReplaySource::Impl {
  ScanQueue& queue;
  ReplayOptions options;
  std::function<void(const Rejected&)> on_rejected;
  Recording recording;
  std::optional<SurveyReader> survey;  // surveys are read scan by scan, to report in time
  SourceCounters counters;
  std::atomic<bool> running{true};
  std::atomic<std::uint64_t> passes{0};

  // Waits for a scan's time; woken by a stop (condition_variable_any's stop_token wait).
  std::mutex mutex;
  std::condition_variable_any wake;
  SourceThread thread;  // stop(): the replay ends before the next scan

  Impl(ScanQueue& q, ReplayOptions o, std::function<void(const Rejected&)> report, Recording r)
      : queue(q), options(std::move(o)), on_rejected(std::move(report)), recording(std::move(r)) {}

  void reject(const Rejected& r) {
    if (on_rejected) on_rejected(r);  // reported before counted: a counter seen, its report made
    counters.count_rejection(r.reason);
  }

  // Waits until the scan is due, then hands it over; false (the scan not handed over) once
  // the replay is to end.
  bool deliver(Scan&& scan, ReplayClock& clock, std::stop_token stop) {
    const auto due = clock.due(scan.timestamp_s, ReplayClock::Clock::now());
    {
      std::unique_lock lock(mutex);
      wake.wait_until(lock, stop, due, [] { return false; });
    }
    if (stop.stop_requested()) return false;
    const std::size_t bytes = scan.pixels.size();
    // Counted before the hand-over, so whoever takes the scan sees it counted.
    counters.accepted.fetch_add(1);
    if (!queue.push(std::move(scan), stop)) {
      counters.accepted.fetch_sub(1);  // shutting down: not handed over
      return false;
    }
    counters.bytes.fetch_add(bytes);
    return true;
  }

  // One pass over a survey, scan by scan, so that a bad scan is reported when it is reached.
  void read_survey(const std::function<void(Scan&&)>& on_scan, bool report, std::stop_token stop) {
    TimestampOrder order;
    for (std::size_t i = 0; i < survey->entries().size(); ++i) {
      if (stop.stop_requested()) return;
      const ScanFilePair& files = survey->entries()[i];
      auto read = detail::read_scan_pair(files, survey->manifest(), options.recording.limits);
      if (auto* rejected = std::get_if<Rejected>(&read)) {
        if (report) reject(*rejected);
        continue;
      }
      Scan& scan = std::get<ScanRead>(read).scan;
      if (Status admitted = order.admit(scan.sequence, scan.timestamp_s); !admitted) {
        if (report) {
          reject({FrameRejection::InvalidScan,
                  fmt::format("{}: {}", files.header->string(), admitted.error().message)});
        }
        continue;
      }
      on_scan(std::move(scan));
    }
  }

  // One pass over a PLUS sequence or KMALL recording. Their readers report problems when the
  // pass ends; a truncated file is Unreadable, everything else a scan that failed its checks.
  void read_recording(const std::function<void(Scan&&)>& on_scan, bool report,
                      std::stop_token stop) {
    const SurveyReadReport result = recording.read(on_scan, {}, stop);
    if (!report || stop.stop_requested()) return;
    for (const std::string& problem : result.problems) {
      const bool truncated = problem.find("truncated") != std::string::npos;
      reject({truncated ? FrameRejection::Unreadable : FrameRejection::InvalidScan, problem});
    }
  }

  // The replay thread. It ends at stop() (the thread's stop token) or when the queue closes;
  // either stops `ending`, which the readers and the waits look at before each scan.
  void run(std::stop_token stopped) {
    std::stop_source ending;
    const std::stop_callback forward(stopped, [&] { ending.request_stop(); });
    const std::stop_token stop = ending.get_token();
    ReplayClock clock(options.speed);
    ReplayLoop loop;
    for (std::uint64_t pass = 0; !stop.stop_requested(); ++pass) {
      // A recording without one valid scan would loop without ever waiting.
      if (pass > 0 && loop.scans() == 0) break;
      passes.store(pass + 1);
      counters.connections.fetch_add(1);  // the recording opened again
      bool first_of_pass = true;
      const auto on_scan = [&](Scan&& scan) {
        if (stop.stop_requested()) return;  // a reader's last scans before it looks
        if (pass == 0) {
          loop.observe(scan);
        } else {
          // Each lap is a new survey over the same ground: the store starts it empty.
          scan.starts_survey = first_of_pass;
          loop.shift(scan, pass);
        }
        first_of_pass = false;
        if (!deliver(std::move(scan), clock, stop)) ending.request_stop();
      };
      if (survey) {
        read_survey(on_scan, pass == 0, stop);
      } else {
        read_recording(on_scan, pass == 0, stop);
      }
      if (!options.loop) break;
    }
    running.store(false);
  }
};

ReplaySource::ReplaySource(const std::filesystem::path& input, ScanQueue& queue,
                           ReplayOptions options,
                           std::function<void(const Rejected&)> on_rejected) {
  if (!std::isfinite(options.speed) || options.speed < 0.0) {
    throw std::runtime_error(fmt::format(
        "replay of {}: speed {} (must be a finite number >= 0; 0 replays as fast as possible)",
        input.string(), options.speed));
  }
  auto recording = open_recording(input, options.recording);
  if (!recording) throw std::runtime_error(recording.error().message);
  impl_ = std::make_unique<Impl>(queue, std::move(options), std::move(on_rejected),
                                 std::move(recording.value()));
  if (impl_->recording.format() == RecordingFormat::Survey) {
    auto survey = SurveyReader::open(input, impl_->options.recording.limits);
    if (!survey) throw std::runtime_error(survey.error().message);
    impl_->survey = std::move(survey.value());
  }
  // The waits and the readers look at the token: no wake is needed.
  impl_->thread.start([this](std::stop_token stop) { impl_->run(stop); });
}

ReplaySource::~ReplaySource() { stop(); }

void ReplaySource::stop() { impl_->thread.stop(); }

std::string ReplaySource::description() const {
  return fmt::format("replay {} {} ×{}{}", to_string(impl_->recording.format()),
                     impl_->recording.path().string(), impl_->options.speed,
                     impl_->options.loop ? " loop" : "");
}

const SourceCounters& ReplaySource::counters() const { return impl_->counters; }
bool ReplaySource::running() const { return impl_->running.load(); }
std::uint64_t ReplaySource::passes() const { return impl_->passes.load(); }

}  // namespace echoslice::io
