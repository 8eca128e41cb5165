#include "echoslice/io/sources/replay_source.hpp"

#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <thread>
#include <variant>

#include <fmt/format.h>

#include "echoslice/io/core/timestamp_order.hpp"
#include "echoslice/io/sources/replay_clock.hpp"
#include "echoslice/io/survey/survey_reader.hpp"
#include "scan_file_rejection.hpp"

namespace echoslice::io {

namespace {

// How long one attempt to hand a scan to a full queue waits before looking at stop(): the
// bound on how long stop() takes while the queue is full.
constexpr std::chrono::milliseconds kPushSlice{10};

// Thrown from the scan callback to leave Recording::read, which has no way to stop early;
// caught on the replay thread, never beyond it.
struct ReplayStopped {};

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

  std::mutex mutex;
  std::condition_variable wake;
  bool stopping = false;  // under mutex
  std::thread thread;

  Impl(ScanQueue& q, ReplayOptions o, std::function<void(const Rejected&)> report, Recording r)
      : queue(q), options(std::move(o)), on_rejected(std::move(report)), recording(std::move(r)) {}

  bool stop_requested() {
    std::lock_guard lock(mutex);
    return stopping;
  }

  void reject(const Rejected& r) {
    if (on_rejected) on_rejected(r);  // reported before counted: a counter seen, its report made
    counters.count_rejection(r.reason);
  }

  // Waits until the scan is due, then hands it over; throws ReplayStopped on stop().
  void deliver(Scan&& scan, ReplayClock& clock) {
    const auto due = clock.due(scan.timestamp_s, ReplayClock::Clock::now());
    {
      std::unique_lock lock(mutex);
      if (wake.wait_until(lock, due, [&] { return stopping; })) throw ReplayStopped{};
    }
    const std::size_t bytes = scan.pixels.size();
    // Counted before the hand-over, so whoever takes the scan sees it counted.
    counters.accepted.fetch_add(1);
    for (;;) {
      const PushResult pushed = queue.try_push_for(std::move(scan), kPushSlice);
      if (pushed == PushResult::Pushed) break;
      if (pushed == PushResult::Closed || stop_requested()) {
        counters.accepted.fetch_sub(1);  // shutting down: not handed over
        throw ReplayStopped{};
      }
    }
    counters.bytes.fetch_add(bytes);
  }

  // One pass over a survey, scan by scan, so that a bad scan is reported when it is reached.
  void read_survey(const std::function<void(Scan&&)>& on_scan, bool report) {
    TimestampOrder order;
    for (std::size_t i = 0; i < survey->entries().size(); ++i) {
      if (stop_requested()) throw ReplayStopped{};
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
  void read_recording(const std::function<void(Scan&&)>& on_scan, bool report) {
    const SurveyReadReport result = recording.read(on_scan);
    if (!report) return;
    for (const std::string& problem : result.problems) {
      const bool truncated = problem.find("truncated") != std::string::npos;
      reject({truncated ? FrameRejection::Unreadable : FrameRejection::InvalidScan, problem});
    }
  }

  void run() {
    ReplayClock clock(options.speed);
    ReplayLoop loop;
    try {
      for (std::uint64_t pass = 0;; ++pass) {
        // A recording without one valid scan would loop without ever waiting.
        if (pass > 0 && loop.scans() == 0) break;
        passes.store(pass + 1);
        counters.connections.fetch_add(1);  // the recording opened again
        const auto on_scan = [&](Scan&& scan) {
          if (pass == 0) {
            loop.observe(scan);
          } else {
            loop.shift(scan, pass);
          }
          deliver(std::move(scan), clock);
        };
        if (survey) {
          read_survey(on_scan, pass == 0);
        } else {
          read_recording(on_scan, pass == 0);
        }
        if (!options.loop || stop_requested()) break;
      }
    } catch (const ReplayStopped&) {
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
  impl_->thread = std::thread([this] { impl_->run(); });
}

ReplaySource::~ReplaySource() { stop(); }

void ReplaySource::stop() {
  {
    std::lock_guard lock(impl_->mutex);
    impl_->stopping = true;
  }
  impl_->wake.notify_all();
  if (impl_->thread.joinable()) impl_->thread.join();
}

std::string ReplaySource::description() const {
  return fmt::format("replay {} {} ×{}{}", to_string(impl_->recording.format()),
                     impl_->recording.path().string(), impl_->options.speed,
                     impl_->options.loop ? " loop" : "");
}

const SourceCounters& ReplaySource::counters() const { return impl_->counters; }
bool ReplaySource::running() const { return impl_->running.load(); }
std::uint64_t ReplaySource::passes() const { return impl_->passes.load(); }

}  // namespace echoslice::io
