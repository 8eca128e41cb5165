// A survey directory being written by an acquisition, watched with inotify: a scan is read
// only once both its files are complete (closed after writing, or renamed in), exactly once
// and bit-exact; bad files are reported naming the file and read again when rewritten; files
// present at start are read first; stop() is prompt.

#include <chrono>
#include <fstream>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "clients/source_waits.hpp"
#include "echoslice/io/sources/watched_directory_source.hpp"
#include "echoslice/io/survey/scan_files.hpp"
#include "echoslice/io/survey/survey_writer.hpp"
#include "echoslice/io/synthetic/synthetic_survey.hpp"
#include "fixtures/temp_dir.hpp"

namespace echoslice::io {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;
namespace fs = std::filesystem;

// One scan as its two files' bytes.
struct ScanBytes {
  Scan scan;
  std::string header;
  std::string bitmap;
};

// Writes `count` 64×48 synthetic scans with SurveyWriter into `staging` and returns them
// with their files' contents; `watched` gets the same survey.toml and an empty scans/.
std::vector<ScanBytes> prepare(const testing::TempDir& dir, std::uint32_t count) {
  SyntheticOptions options;
  options.pings = count;
  options.width = 64;
  options.height = 48;
  const SyntheticSurvey synthetic(options);
  auto writer = SurveyWriter::create(dir / "staging", synthetic.manifest());
  EXPECT_TRUE(writer.ok());
  std::vector<ScanBytes> scans;
  for (std::uint32_t i = 0; i < count; ++i) {
    Scan scan = synthetic.scan(i);
    scan.timestamp_s = 500.0 + 0.25 * i;
    EXPECT_TRUE(writer->write(scan).ok());
    const fs::path stem = dir / "staging" / "scans" / scan_file_stem(i);
    scans.push_back({std::move(scan), testing::read_file(stem.string() + ".toml"),
                     testing::read_file(stem.string() + ".png")});
  }
  fs::create_directories(dir / "watched" / "scans");
  fs::copy_file(dir / "staging" / "survey.toml", dir / "watched" / "survey.toml");
  return scans;
}

// Writes half, flushes, waits, writes the rest and closes: what a slow writer looks like.
void write_slowly(const fs::path& file, const std::string& bytes) {
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  const std::size_t half = bytes.size() / 2;
  out.write(bytes.data(), static_cast<std::streamsize>(half));
  out.flush();
  std::this_thread::sleep_for(20ms);
  out.write(bytes.data() + half, static_cast<std::streamsize>(bytes.size() - half));
}

using testing::eventually;
using testing::take;

void expect_same_scan(const Scan& actual, const Scan& expected) {
  EXPECT_EQ(actual.sequence, expected.sequence);
  // Headers hold timestamps as shortest round-trip decimals.
  EXPECT_NEAR(actual.timestamp_s, expected.timestamp_s, 1e-12 * expected.timestamp_s);
  EXPECT_EQ(actual.pixels, expected.pixels) << "pixels not bit-exact";
}

using testing::Reports;

TEST(WatchedDirectorySource, SlowWritesGiveOneScanOnlyOnceBothFilesAreComplete) {
  testing::TempDir dir;
  const std::vector<ScanBytes> scans = prepare(dir, 2);
  const fs::path watched = dir / "watched" / "scans";
  ScanQueue queue(8);
  WatchedDirectorySource source(dir / "watched", queue);

  // Scan 0: header first, then bitmap.
  write_slowly(watched / "000000.toml", scans[0].header);
  EXPECT_TRUE(queue.take_all(50ms).empty()) << "read with its bitmap missing";
  std::ofstream bitmap(watched / "000000.png", std::ios::binary);
  bitmap.write(scans[0].bitmap.data(), 100);
  bitmap.flush();
  EXPECT_TRUE(queue.take_all(50ms).empty()) << "read with its bitmap still open";
  bitmap.write(scans[0].bitmap.data() + 100,
               static_cast<std::streamsize>(scans[0].bitmap.size() - 100));
  bitmap.close();
  std::vector<Scan> taken = take(queue, 1);
  ASSERT_EQ(taken.size(), 1u);
  expect_same_scan(taken[0], scans[0].scan);

  // Scan 1: bitmap first, then header.
  write_slowly(watched / "000001.png", scans[1].bitmap);
  EXPECT_TRUE(queue.take_all(50ms).empty()) << "read with its header missing";
  write_slowly(watched / "000001.toml", scans[1].header);
  taken = take(queue, 1);
  ASSERT_EQ(taken.size(), 1u);
  expect_same_scan(taken[0], scans[1].scan);

  EXPECT_TRUE(queue.take_all(50ms).empty()) << "a scan was read twice";
  EXPECT_EQ(source.counters().accepted.load(), 2u);
  EXPECT_EQ(source.counters().rejected_total(), 0u);
}

TEST(WatchedDirectorySource, FilesRenamedIntoPlaceAreReadOnceAndTemporariesPassedOver) {
  testing::TempDir dir;
  const std::vector<ScanBytes> scans = prepare(dir, 2);
  const fs::path watched = dir / "watched" / "scans";
  ScanQueue queue(8);
  Reports reports;
  WatchedDirectorySource source(dir / "watched", queue, {}, reports.callback());
  // As SurveyWriter does: N.partial.EXT, then a rename.
  write_slowly(watched / "000000.partial.png", scans[0].bitmap);
  write_slowly(watched / "000000.partial.toml", scans[0].header);
  EXPECT_TRUE(queue.take_all(50ms).empty()) << "a temporary file was read";
  fs::rename(watched / "000000.partial.png", watched / "000000.png");
  fs::rename(watched / "000000.partial.toml", watched / "000000.toml");
  // A hidden temporary written elsewhere and moved in.
  testing::write_file(dir / "outside.png", scans[1].bitmap);
  testing::write_file(watched / ".000001.toml.tmp", scans[1].header);
  fs::rename(dir / "outside.png", watched / "000001.png");
  fs::rename(watched / ".000001.toml.tmp", watched / "000001.toml");

  const std::vector<Scan> taken = take(queue, 2);
  ASSERT_EQ(taken.size(), 2u);
  expect_same_scan(taken[0], scans[0].scan);
  expect_same_scan(taken[1], scans[1].scan);
  EXPECT_TRUE(queue.take_all(50ms).empty());
  EXPECT_TRUE(reports.get().empty());
}

TEST(WatchedDirectorySource, BadHeaderIsReportedNamingTheFileAndReadAgainWhenRewritten) {
  testing::TempDir dir;
  const std::vector<ScanBytes> scans = prepare(dir, 2);
  const fs::path watched = dir / "watched" / "scans";
  ScanQueue queue(8);
  Reports reports;
  WatchedDirectorySource source(dir / "watched", queue, {}, reports.callback());

  testing::write_file(watched / "000000.png", scans[0].bitmap);
  testing::write_file(watched / "000000.toml", "timestamp = [\n");  // not TOML
  ASSERT_TRUE(
      eventually([&] { return source.counters().rejected_for(FrameRejection::Unreadable) == 1; }));
  EXPECT_TRUE(queue.take_all(20ms).empty());
  std::vector<Rejected> seen = reports.get();
  ASSERT_EQ(seen.size(), 1u);
  EXPECT_NE(seen[0].message.find("000000.toml"), std::string::npos) << seen[0].message;

  testing::write_file(watched / "000000.toml", scans[0].header);  // the writer tries again
  std::vector<Scan> taken = take(queue, 1);
  ASSERT_EQ(taken.size(), 1u);
  expect_same_scan(taken[0], scans[0].scan);

  // A header that reads but fails validation is an invalid scan, fixed the same way.
  std::string skewed = scans[1].header;
  const std::size_t pose = skewed.find("pose = [");
  ASSERT_NE(pose, std::string::npos);
  const std::size_t first = skewed.find_first_of("-0123456789", pose + 8);
  const std::size_t comma = skewed.find(',', first);
  skewed.replace(first, comma - first, "2.0");  // pose[0]: no longer a rotation
  testing::write_file(watched / "000001.png", scans[1].bitmap);
  testing::write_file(watched / "000001.toml", skewed);
  ASSERT_TRUE(
      eventually([&] { return source.counters().rejected_for(FrameRejection::InvalidScan) == 1; }));
  seen = reports.get();
  ASSERT_EQ(seen.size(), 2u);
  EXPECT_NE(seen[1].message.find("000001.toml"), std::string::npos) << seen[1].message;
  testing::write_file(watched / "000001.toml", scans[1].header);
  taken = take(queue, 1);
  ASSERT_EQ(taken.size(), 1u);
  expect_same_scan(taken[0], scans[1].scan);
  EXPECT_EQ(source.counters().accepted.load(), 2u);
}

TEST(WatchedDirectorySource, SurveyTomlWrittenLaterGivesTheDefaultGeometryAndRetriesScans) {
  testing::TempDir dir;
  const std::vector<ScanBytes> scans = prepare(dir, 1);
  const fs::path watched = dir / "watched";
  fs::remove(watched / "survey.toml");
  ScanQueue queue(8);
  Reports reports;
  WatchedDirectorySource source(watched, queue, {}, reports.callback());
  // SurveyWriter left [geometry] to survey.toml, which is not there yet.
  testing::write_file(watched / "scans" / "000000.png", scans[0].bitmap);
  testing::write_file(watched / "scans" / "000000.toml", scans[0].header);
  ASSERT_TRUE(
      eventually([&] { return source.counters().rejected_for(FrameRejection::InvalidScan) == 1; }));
  const std::vector<Rejected> seen = reports.get();
  ASSERT_EQ(seen.size(), 1u);
  EXPECT_NE(seen[0].message.find("no geometry"), std::string::npos) << seen[0].message;
  fs::copy_file(dir / "staging" / "survey.toml", watched / "survey.toml");
  const std::vector<Scan> taken = take(queue, 1);
  ASSERT_EQ(taken.size(), 1u);
  expect_same_scan(taken[0], scans[0].scan);
}

TEST(WatchedDirectorySource, FilesPresentAtStartAreReadFirstInNumberOrder) {
  testing::TempDir dir;
  const std::vector<ScanBytes> scans = prepare(dir, 4);
  const fs::path watched = dir / "watched" / "scans";
  for (std::size_t i : {2u, 0u, 1u}) {
    testing::write_file(watched / (scan_file_stem(i) + ".toml"), scans[i].header);
    testing::write_file(watched / (scan_file_stem(i) + ".png"), scans[i].bitmap);
  }
  ScanQueue queue(8);
  WatchedDirectorySource source(dir / "watched", queue);
  testing::write_file(watched / "000003.png", scans[3].bitmap);
  testing::write_file(watched / "000003.toml", scans[3].header);
  const std::vector<Scan> taken = take(queue, 4);
  ASSERT_EQ(taken.size(), 4u);
  for (std::size_t i = 0; i < 4; ++i) expect_same_scan(taken[i], scans[i].scan);
  EXPECT_TRUE(queue.take_all(50ms).empty());
}

TEST(WatchedDirectorySource, WithoutIngestExistingOnlyScansCompletedLaterAreRead) {
  testing::TempDir dir;
  const std::vector<ScanBytes> scans = prepare(dir, 3);
  const fs::path watched = dir / "watched" / "scans";
  testing::write_file(watched / "000000.toml", scans[0].header);
  testing::write_file(watched / "000000.png", scans[0].bitmap);
  testing::write_file(watched / "000001.toml", scans[1].header);  // half a pair
  ScanQueue queue(8);
  WatchedDirectoryOptions options;
  options.ingest_existing = false;
  WatchedDirectorySource source(dir / "watched", queue, options);
  testing::write_file(watched / "000001.png", scans[1].bitmap);
  testing::write_file(watched / "000002.png", scans[2].bitmap);
  testing::write_file(watched / "000002.toml", scans[2].header);
  const std::vector<Scan> taken = take(queue, 2);
  ASSERT_EQ(taken.size(), 2u);
  expect_same_scan(taken[0], scans[1].scan);
  expect_same_scan(taken[1], scans[2].scan);
  EXPECT_TRUE(queue.take_all(50ms).empty());
}

TEST(WatchedDirectorySource, StopIsPromptWhileIdleAndWhileTheQueueIsFull) {
  testing::TempDir dir;
  const std::vector<ScanBytes> scans = prepare(dir, 3);
  const fs::path watched = dir / "watched" / "scans";
  {
    ScanQueue queue(1);
    WatchedDirectorySource source(dir / "watched", queue);
    std::this_thread::sleep_for(20ms);
    const auto start = Clock::now();
    source.stop();
    EXPECT_LT(Clock::now() - start, 200ms);
    EXPECT_FALSE(source.running());
  }
  for (std::size_t i = 0; i < 3; ++i) {
    testing::write_file(watched / (scan_file_stem(i) + ".toml"), scans[i].header);
    testing::write_file(watched / (scan_file_stem(i) + ".png"), scans[i].bitmap);
  }
  ScanQueue queue(1);
  WatchedDirectorySource source(dir / "watched", queue);
  ASSERT_TRUE(eventually([&] { return queue.size() == 1; }));
  std::this_thread::sleep_for(20ms);  // the watcher now waits for room
  const auto start = Clock::now();
  source.stop();
  EXPECT_LT(Clock::now() - start, 200ms);
  EXPECT_EQ(source.counters().accepted.load(), 1u);
  EXPECT_EQ(queue.take_all().size(), 1u);  // the queue stays open for other sources
}

TEST(WatchedDirectorySource, MissingDirectoryThrowsNamingThePath) {
  testing::TempDir dir;
  ScanQueue queue(1);
  for (const fs::path& missing : {dir / "nowhere", dir.path()}) {  // the second lacks scans/
    try {
      WatchedDirectorySource source(missing, queue);
      FAIL() << "expected std::runtime_error for " << missing;
    } catch (const std::runtime_error& error) {
      EXPECT_NE(std::string(error.what()).find(missing.string()), std::string::npos)
          << error.what();
    }
  }
}

}  // namespace
}  // namespace echoslice::io
