// Replaying a recording as a live source: a small synthetic survey on disk replayed in order
// and bit-exact, paced by the recorded timestamps × speed, looping with timestamps and
// sequence numbers that keep increasing, bad scans counted with the rest kept, and a stop()
// that returns promptly while the replay waits for a scan's time or for room in the queue.

#include <atomic>
#include <chrono>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "clients/source_waits.hpp"
#include "echoslice/io/sources/replay_clock.hpp"
#include "echoslice/io/sources/replay_source.hpp"
#include "echoslice/io/survey/scan_files.hpp"
#include "echoslice/io/survey/survey_writer.hpp"
#include "echoslice/io/synthetic/synthetic_survey.hpp"
#include "fixtures/shared_data.hpp"
#include "fixtures/temp_dir.hpp"

namespace echoslice::io {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

constexpr double kFirstTimestamp_s = 1000.0;
constexpr double kInterval_s = 0.1;

SyntheticSurvey small_synthetic(std::uint32_t count) {
  SyntheticOptions options;
  options.pings = count;
  options.width = 64;
  options.height = 48;
  return SyntheticSurvey(options);
}

// Ten 64×48 synthetic sonar scans, 0.1 s apart, sequences 5…14, each with metadata of its
// own, written as a survey.
std::vector<Scan> write_survey(const std::filesystem::path& dir, std::uint32_t count = 10) {
  const SyntheticSurvey synthetic = small_synthetic(count);
  auto writer = SurveyWriter::create(dir, synthetic.manifest());
  EXPECT_TRUE(writer.ok()) << (writer.ok() ? "" : writer.error().message);
  std::vector<Scan> scans;
  for (std::uint32_t i = 0; i < count; ++i) {
    Scan scan = synthetic.scan(i);
    scan.timestamp_s = kFirstTimestamp_s + kInterval_s * i;
    scan.sequence = 5 + i;
    // Each header's own [metadata], which the replay must pass on.
    scan.metadata = {i % 2 == 0 ? Modality::Sonar : Modality::Other,
                     DbScale{DbQuantity::Sv, -80.0 - i, -20.0}};
    const Status written = writer->write(scan);
    EXPECT_TRUE(written.ok()) << (written.ok() ? "" : written.error().message);
    scans.push_back(std::move(scan));
  }
  return scans;
}

using testing::eventually;
using testing::take;

// Designated initializers would warn of the fields left out (-Wmissing-field-initializers).
ReplayOptions at_speed(double speed, bool loop = false) {
  ReplayOptions options;
  options.speed = speed;
  options.loop = loop;
  return options;
}

void expect_same_scan(const Scan& actual, const Scan& expected, std::size_t index) {
  EXPECT_EQ(actual.sequence, expected.sequence) << "scan " << index;
  // Headers hold timestamps as shortest round-trip decimals.
  EXPECT_NEAR(actual.timestamp_s, expected.timestamp_s, 1e-12 * expected.timestamp_s);
  EXPECT_EQ(actual.width, expected.width);
  EXPECT_EQ(actual.height, expected.height);
  EXPECT_EQ(actual.pixels, expected.pixels) << "scan " << index << ": pixels not bit-exact";
  EXPECT_EQ(actual.metadata, expected.metadata) << "scan " << index;
}

TEST(ReplayClock, ScanKIsDueTkMinusT0OverSpeedAfterTheFirst) {
  ReplayClock clock(10.0);
  const Clock::time_point start{std::chrono::seconds(50)};
  EXPECT_EQ(clock.due(1000.0, start), start);  // the first anchors the clock
  // 0.1 s recorded at ×10 is 10 ms; `now` later than the anchor does not move it.
  const auto ten_ms = clock.due(1000.1, start + 3ms) - start;
  EXPECT_NEAR(std::chrono::duration<double>(ten_ms).count(), 0.010, 1e-9);
  const auto ninety_ms = clock.due(1000.9, start + 500ms) - start;
  EXPECT_NEAR(std::chrono::duration<double>(ninety_ms).count(), 0.090, 1e-9);
}

TEST(ReplayClock, SpeedZeroMakesEveryScanDueAtOnce) {
  ReplayClock clock(0.0);
  const Clock::time_point start{std::chrono::seconds(50)};
  EXPECT_EQ(clock.due(1000.0, start), start);
  EXPECT_EQ(clock.due(5000.0, start + 1ms), start + 1ms);
}

TEST(ReplayLoop, ShiftsEachPassByDurationPlusOneMeanInterval) {
  ReplayLoop loop;
  for (int i = 0; i < 10; ++i) {
    Scan scan;
    scan.timestamp_s = kFirstTimestamp_s + kInterval_s * i;
    scan.sequence = static_cast<std::uint64_t>(5 + i);
    loop.observe(scan);
  }
  EXPECT_NEAR(loop.period_s(), 0.9 + 0.1, 1e-12);
  EXPECT_EQ(loop.sequence_period(), 10u);
  Scan first;
  first.timestamp_s = kFirstTimestamp_s;
  first.sequence = 5;
  loop.shift(first, 2);
  EXPECT_NEAR(first.timestamp_s, kFirstTimestamp_s + 2.0, 1e-9);
  EXPECT_EQ(first.sequence, 25u);
}

TEST(ReplayLoop, OneScanRecordingRepeatsEverySecond) {
  ReplayLoop loop;
  Scan scan;
  scan.timestamp_s = 7.0;
  scan.sequence = 3;
  loop.observe(scan);
  EXPECT_EQ(loop.period_s(), 1.0);
  loop.shift(scan, 1);
  EXPECT_EQ(scan.timestamp_s, 8.0);
  EXPECT_EQ(scan.sequence, 4u);
}

TEST(ReplaySource, ReplaysEveryScanInOrderAndBitExact) {
  testing::TempDir dir;
  const std::vector<Scan> expected = write_survey(dir / "survey");
  ScanQueue queue(3);  // smaller than the survey: the replay waits for room, loses nothing
  ReplaySource replay(dir / "survey", queue, at_speed(0.0));
  const std::vector<Scan> scans = take(queue, expected.size());
  ASSERT_EQ(scans.size(), expected.size());
  for (std::size_t i = 0; i < scans.size(); ++i) expect_same_scan(scans[i], expected[i], i);
  EXPECT_TRUE(eventually([&] { return !replay.running(); }));
  EXPECT_EQ(replay.counters().accepted.load(), expected.size());
  EXPECT_EQ(replay.counters().rejected_total(), 0u);
  EXPECT_TRUE(queue.take_all(30ms).empty());
}

TEST(ReplaySource, PacesAtTheRecordedIntervalsTimesSpeed) {
  testing::TempDir dir;
  write_survey(dir / "survey");
  ScanQueue queue(16);
  const auto start = Clock::now();
  ReplaySource replay(dir / "survey", queue, at_speed(10.0));
  const std::vector<Scan> scans = take(queue, 10);
  const double elapsed_s = std::chrono::duration<double>(Clock::now() - start).count();
  ASSERT_EQ(scans.size(), 10u);
  // 9 intervals of 0.1 s at ×10: 90 ms nominal. At least 80 % of it; the upper bound only
  // catches a replay that ignores speed (900 ms), leaving room for a loaded machine.
  EXPECT_GE(elapsed_s, 0.8 * 0.090);
  EXPECT_LT(elapsed_s, 0.8);
}

TEST(ReplaySource, LoopKeepsTimestampsAndSequencesIncreasingAcrossPasses) {
  testing::TempDir dir;
  const std::vector<Scan> expected = write_survey(dir / "survey");
  ScanQueue queue(4);
  ReplaySource replay(dir / "survey", queue, at_speed(0.0, true));
  const std::vector<Scan> scans = take(queue, 25);
  replay.stop();
  ASSERT_GE(scans.size(), 25u);
  for (std::size_t i = 1; i < scans.size(); ++i) {
    EXPECT_GT(scans[i].timestamp_s, scans[i - 1].timestamp_s) << "scan " << i;
    EXPECT_EQ(scans[i].sequence, scans[i - 1].sequence + 1) << "scan " << i;
  }
  // Pass 2 (index 20) is pass 0 two periods later: duration 0.9 s + mean interval 0.1 s.
  EXPECT_NEAR(scans[20].timestamp_s, expected[0].timestamp_s + 2.0, 1e-9);
  EXPECT_EQ(scans[20].sequence, expected[0].sequence + 20);
  EXPECT_EQ(scans[20].pixels, expected[0].pixels);
  // Each later pass is a new survey over the same ground (its first scan says so), so that a
  // store lets go of the lap before it instead of stacking the laps in one place.
  for (std::size_t i = 0; i < scans.size(); ++i) {
    EXPECT_EQ(scans[i].starts_survey, i == 10 || i == 20) << "scan " << i;
  }
  EXPECT_GE(replay.passes(), 3u);
  EXPECT_FALSE(replay.running());
}

TEST(ReplaySource, BadScanFilesAreReportedAndCountedAndTheOthersKept) {
  testing::TempDir dir;
  std::vector<Scan> expected = write_survey(dir / "survey");
  const auto scans_dir = dir / "survey" / "scans";
  testing::write_file(scans_dir / "000003.png", "not a PNG at all");  // the bitmap is unreadable
  Scan skewed = expected[6];
  skewed.pose[0][0] = 2.0;  // not a rotation: reads, fails validation
  ASSERT_TRUE(write_scan_files(dir / "survey", 6, skewed, small_synthetic(10).manifest()).ok());

  std::mutex mutex;
  std::vector<Rejected> reports;
  ScanQueue queue(16);
  ReplaySource replay(dir / "survey", queue, at_speed(0.0), [&](const Rejected& r) {
    std::lock_guard lock(mutex);
    reports.push_back(r);
  });
  const std::vector<Scan> scans = take(queue, 8);
  ASSERT_TRUE(eventually([&] { return !replay.running(); }));
  ASSERT_EQ(scans.size(), 8u);
  std::size_t k = 0;
  for (std::size_t i = 0; i < expected.size(); ++i) {
    if (i == 3 || i == 6) continue;
    expect_same_scan(scans[k++], expected[i], i);
  }
  EXPECT_EQ(replay.counters().rejected_for(FrameRejection::Unreadable), 1u);
  EXPECT_EQ(replay.counters().rejected_for(FrameRejection::InvalidScan), 1u);
  std::lock_guard lock(mutex);
  ASSERT_EQ(reports.size(), 2u);
  EXPECT_EQ(reports[0].reason, FrameRejection::Unreadable);
  EXPECT_NE(reports[0].message.find("000003.png"), std::string::npos) << reports[0].message;
  EXPECT_EQ(reports[1].reason, FrameRejection::InvalidScan);
  EXPECT_NE(reports[1].message.find("000006.toml"), std::string::npos) << reports[1].message;
}

TEST(ReplaySource, StopReturnsPromptlyWhileWaitingForTheNextScansTime) {
  testing::TempDir dir;
  write_survey(dir / "survey");
  ScanQueue queue(16);
  // ×0.001: the second scan is due 100 s after the first.
  ReplaySource replay(dir / "survey", queue, at_speed(0.001));
  ASSERT_EQ(take(queue, 1).size(), 1u);
  const auto start = Clock::now();
  replay.stop();
  EXPECT_LT(Clock::now() - start, 200ms);
  EXPECT_FALSE(replay.running());
  EXPECT_EQ(replay.counters().accepted.load(), 1u);
}

TEST(ReplaySource, StopReturnsPromptlyWhileTheQueueIsFullAndLeavesItOpen) {
  testing::TempDir dir;
  write_survey(dir / "survey");
  ScanQueue queue(1);
  ReplaySource replay(dir / "survey", queue, at_speed(0.0));
  ASSERT_TRUE(eventually([&] { return queue.size() == 1; }));
  std::this_thread::sleep_for(20ms);  // the replay now waits for room
  const auto start = Clock::now();
  replay.stop();
  EXPECT_LT(Clock::now() - start, 200ms);
  EXPECT_EQ(replay.counters().accepted.load(), 1u);  // the one waiting was not handed over
  // Other sources may share the queue: it still takes scans.
  EXPECT_EQ(queue.take_all().size(), 1u);
  EXPECT_EQ(queue.try_push_for(Scan{}, 1ms), PushResult::Pushed);
}

TEST(ReplaySource, ReplaysAPlusSequenceAsItsReaderReadsIt) {
  const std::string file = "ultrasound/NwirePhantomFreehand.igs.mha";
  ECHOSLICE_REQUIRE_SHARED_DATA(file);
  const auto input = testing::shared_data_dir() / file;
  auto recording = open_recording(input);
  ASSERT_TRUE(recording.ok());
  std::vector<Scan> expected;
  const SurveyReadReport report =
      recording->read([&](Scan&& scan) { expected.push_back(std::move(scan)); });
  ASSERT_FALSE(expected.empty());

  ScanQueue queue(4);
  std::atomic<std::size_t> reported{0};
  ReplaySource replay(input, queue, at_speed(0.0), [&](const Rejected&) { ++reported; });
  const std::vector<Scan> scans = take(queue, expected.size());
  ASSERT_TRUE(eventually([&] { return !replay.running(); }));
  ASSERT_EQ(scans.size(), expected.size());
  for (std::size_t i = 0; i < scans.size(); ++i) {
    EXPECT_EQ(scans[i].timestamp_s, expected[i].timestamp_s) << "frame " << i;
    EXPECT_EQ(scans[i].pixels, expected[i].pixels) << "frame " << i;
    EXPECT_EQ(scans[i].metadata, (ScanMetadata{Modality::Ultrasound, std::nullopt}));
  }
  // The reader's problems are reported (and counted) when the pass ends.
  EXPECT_EQ(reported.load(), report.problems.size());
  EXPECT_EQ(replay.counters().rejected_total(), report.problems.size());
}

TEST(ReplaySource, UnusableInputThrowsNamingThePath) {
  testing::TempDir dir;
  ScanQueue queue(1);
  const auto missing = dir / "no-such-survey";
  try {
    ReplaySource replay(missing, queue);
    FAIL() << "expected std::runtime_error";
  } catch (const std::runtime_error& error) {
    EXPECT_NE(std::string(error.what()).find(missing.string()), std::string::npos) << error.what();
  }
  write_survey(dir / "survey");
  EXPECT_THROW(ReplaySource(dir / "survey", queue, at_speed(-1.0)), std::runtime_error);
}

}  // namespace
}  // namespace echoslice::io
