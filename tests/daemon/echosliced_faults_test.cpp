// Fault injection on echosliced as a user runs it (issue 10): a renderer slowed on purpose, a
// SIGTERM while scans and frames are in flight, a configuration reload with a bad file. The
// daemon is the real executable; scans come over real sockets on loopback; what it did is read
// back from its status file, its log, its frame file and /proc.

#include <signal.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <regex>
#include <string>
#include <thread>
#include <vector>

#include <OpenImageIO/imagebuf.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "clients/http_client.hpp"
#include "clients/scan_sender.hpp"
#include "fixtures/temp_dir.hpp"
#include "process/child_process.hpp"
#include "process/echosliced_status.hpp"

namespace echoslice {
namespace {

using nlohmann::json;
using testing::ChildProcess;
using testing::daemon_args;
using ::testing::HasSubstr;
using testing::listening_port;
using testing::read_status;
using testing::resident_bytes;
using testing::ScanSender;
using testing::status_when;
using namespace std::chrono_literals;

// The sanitizers change what the slowed-renderer test bounds: AddressSanitizer keeps freed
// memory in quarantine (256 MB), ThreadSanitizer adds shadow memory and slows decoding several
// times. Its bounds on time and memory are checked in the plain build; the accounting in all.
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
constexpr bool kInstrumented = true;
#else
constexpr bool kInstrumented = false;
#endif

const char* const kTcpSource = R"({type = "tcp", listen = "127.0.0.1:0"})";

TEST(EchoslicedFaults, ASlowedRendererSkipsFramesNotScansAndItsMemoryStaysBounded) {
  testing::TempDir dir;
  // Each frame waits 1 s first, ten times the frame period: the renderer lags the scans.
  ChildProcess daemon(
      daemon_args(dir, {"--source", kTcpSource, "--set", "daemon.render_delay_s=1", "--set",
                        "store.capacity=32", "--set", "ingest.queue_capacity=256"}),
      dir / "log.txt");
  const auto listening = status_when(dir, daemon, [](const json&) { return true; });
  ASSERT_TRUE(listening) << daemon.output();
  constexpr std::uint64_t kScans = 600;
  constexpr double kRateHz = 100.0;  // 15 MB/s; one 1 s delay lets ~100 scans queue up
  const auto begin = std::chrono::steady_clock::now();
  ScanSender sender(listening_port(*listening), kScans, kRateHz);

  // Resident memory once scans flow and the store has its layers, then its peak while the
  // remaining scans (the bulk of the 89 MB sent) come in.
  std::uint64_t baseline = 0;
  std::uint64_t peak = 0;
  while (!sender.finished() && daemon.running()) {
    const std::uint64_t rss = resident_bytes(daemon.pid());
    if (baseline == 0 && sender.sent() >= 150) baseline = rss;
    if (baseline != 0) peak = std::max(peak, rss);
    std::this_thread::sleep_for(50ms);
  }
  const double send_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
  ASSERT_EQ(sender.sent(), kScans) << daemon.output();
  // Every scan stored, and shown: in a frame of its own or in a later one.
  const auto all_in = status_when(dir, daemon, [](const json& s) {
    return s["store"]["stored"] == kScans &&
           s["frames"]["rendered"].get<std::uint64_t>() +
                   s["frames"]["scans_without_own_frame"].get<std::uint64_t>() ==
               kScans;
  });
  ASSERT_TRUE(all_in) << daemon.output();
  const json& status = *all_in;
  EXPECT_EQ(status["sources"][0]["accepted"], kScans);
  EXPECT_EQ(status["sources"][0]["rejected"], 0);
  // The sender was never held back for long: the queue took what arrived during each delay.
  if (!kInstrumented) {
    EXPECT_LT(send_s, static_cast<double>(kScans) / kRateHz + 3.0)
        << "ingest stalled behind the slow renderer";
  }
  // Frames were skipped instead: at most one a second (plus the one in flight at the end).
  const auto frames = status["frames"]["rendered"].get<std::uint64_t>();
  EXPECT_LE(frames, static_cast<std::uint64_t>(send_s) + 2) << status.dump(2);
  // ~100 scans arrive during each delay, more than the store's 32: the older ones were let go
  // in the queue (superseded), counted as stored.
  EXPECT_GT(status["store"]["superseded"].get<std::uint64_t>(), 0u) << status.dump(2);
  // Bounded memory: the scans sent after the baseline would take 67 MB if they were kept; the
  // daemon holds at most a store's worth in the queue (32 scans, 5 MB; the queue's own bound
  // is 256) and a store of 32 layers it already had.
  RecordProperty("baseline_mib", static_cast<int>(baseline >> 20));
  RecordProperty("peak_mib", static_cast<int>(peak >> 20));
  EXPECT_GT(baseline, 0u);
  if (!kInstrumented) {
    EXPECT_LT(peak, baseline + 48u * 1024 * 1024)
        << "baseline " << baseline / 1048576 << " MiB, peak " << peak / 1048576 << " MiB";
  }
  daemon.signal(SIGTERM);
  EXPECT_EQ(daemon.wait(30s), 0) << daemon.output();
}

TEST(EchoslicedFaults, NewerScansSupersedeQueuedOnesInsteadOfHoldingTheSenderBack) {
  // A queue of 16 in front of a store of 8 and a renderer that takes 2 s a frame: held back
  // by a full queue, 300 scans would need 19 frames (38 s) to get in. The store's rule judges
  // each scan on arrival, so a queued scan with 8 newer ones behind it is let go at once —
  // the store would evict it before any frame could show it — and the sender runs free. The
  // bounds count frames, not seconds: they hold however slowly the build decodes (TSan).
  testing::TempDir dir;
  ChildProcess daemon(
      daemon_args(dir, {"--source", kTcpSource, "--set", "daemon.render_delay_s=2", "--set",
                        "store.capacity=8", "--set", "ingest.queue_capacity=16"}),
      dir / "log.txt");
  const auto listening = status_when(dir, daemon, [](const json&) { return true; });
  ASSERT_TRUE(listening) << daemon.output();
  constexpr std::uint64_t kScans = 300;
  ScanSender sender(listening_port(*listening), kScans, 0.0);
  const auto all_in = status_when(dir, daemon, [](const json& s) {
    return s["store"]["stored"].get<std::uint64_t>() == kScans;
  });
  ASSERT_TRUE(all_in) << daemon.output();
  const json& status = *all_in;
  EXPECT_EQ(status["sources"][0]["accepted"], kScans);
  EXPECT_EQ(status["store"]["refused"], 0);
  // All of them in while only a few frames rendered (a full queue would have needed 19): the
  // queue never held the sender back. 8 frames leave the sender 14 s.
  EXPECT_LE(status["frames"]["rendered"].get<std::uint64_t>(), 8u) << status.dump(2);
  EXPECT_GT(status["store"]["superseded"].get<std::uint64_t>(), 0u) << status.dump(2);
  EXPECT_LE(status["queue"]["queued"].get<std::uint64_t>(), 8u);
  daemon.signal(SIGTERM);
  EXPECT_EQ(daemon.wait(30s), 0) << daemon.output();
}

TEST(EchoslicedFaults, SigtermUnderLoadExitsCleanlyAndLeavesOnlyWholeFiles) {
  testing::TempDir dir;
  ChildProcess daemon(
      daemon_args(dir, {"--source", kTcpSource, "--set", "daemon.status_interval_s=0.02"}),
      dir / "log.txt");
  const auto listening = status_when(dir, daemon, [](const json& s) { return s.contains("http"); });
  ASSERT_TRUE(listening) << daemon.output();
  std::smatch match;
  const std::string url = (*listening)["http"]["url"];
  ASSERT_TRUE(std::regex_match(url, match, std::regex(R"(http://127\.0\.0\.1:(\d+)/)"))) << url;
  const auto http_port = static_cast<std::uint16_t>(std::stoi(match[1]));

  // Scans as fast as the daemon takes them, and two MJPEG clients taking every frame.
  ScanSender sender(listening_port(*listening), 1'000'000, 0.0);
  std::atomic<bool> stop_readers{false};
  std::atomic<int> parts{0};
  std::vector<std::thread> readers;
  for (int i = 0; i < 2; ++i) {
    readers.emplace_back([&] {
      testing::HttpClient client(http_port);
      if (client.send_get("/stream.mjpg") || client.read_stream_head().status != 200) return;
      while (!stop_readers.load() && client.read_part("echosliceframe")) parts.fetch_add(1);
    });
  }
  const auto loaded = status_when(dir, daemon, [&](const json& s) {
    return s["store"]["stored"].get<int>() >= 100 && s["frames"]["rendered"].get<int>() >= 5 &&
           parts.load() >= 4;
  });
  ASSERT_TRUE(loaded) << daemon.output();

  daemon.signal(SIGTERM);
  const auto exit_status = daemon.wait(20s);
  stop_readers.store(true);
  for (std::thread& reader : readers) reader.join();
  ASSERT_EQ(exit_status, 0) << daemon.output();
  EXPECT_THAT(daemon.output(), HasSubstr("stopped by SIGTERM"));

  // Whole files only: the status parses, the frame decodes at its size, no partial is left.
  const auto last = read_status(dir);
  ASSERT_TRUE(last);
  // Every scan the source accepted entered the store before the exit.
  EXPECT_EQ((*last)["store"]["stored"], (*last)["sources"][0]["accepted"]) << last->dump(2);
  EXPECT_EQ((*last)["store"]["refused"], 0);
  OIIO::ImageBuf frame((dir / "frame.png").string());
  ASSERT_TRUE(frame.read()) << frame.geterror();
  EXPECT_EQ(frame.spec().width, 96);
  EXPECT_EQ(frame.spec().height, 64);
  for (const auto& entry : std::filesystem::directory_iterator(dir.path())) {
    EXPECT_THAT(entry.path().filename().string(), ::testing::Not(HasSubstr(".partial")));
  }
}

TEST(EchoslicedFaults, ScansOutOfTimeOrderAreRefusedByTheStoreAndTheDaemonGoesOn) {
  // A second sender replaying what the first sent, a clock stepped back: each scan that is
  // not later than the newest stored is refused with its reason and counted; the scans around
  // them are stored. (This reached an assertion in the store and aborted the daemon.)
  testing::TempDir dir;
  ChildProcess daemon(daemon_args(dir, {"--source", kTcpSource}), dir / "log.txt");
  const auto listening = status_when(dir, daemon, [](const json& s) { return s.contains("http"); });
  ASSERT_TRUE(listening) << daemon.output();
  namespace asio = boost::asio;
  asio::io_context io;
  asio::ip::tcp::socket socket(io);
  socket.connect({asio::ip::make_address("127.0.0.1"), listening_port(*listening)});
  for (std::uint64_t n : {0, 1, 2, 1, 2, 3, 4}) {
    asio::write(socket, asio::buffer(io::encode_scan(testing::numbered_scan(n))));
  }
  const auto done = status_when(dir, daemon, [](const json& s) {
    return s["store"]["stored"].get<int>() + s["store"]["refused"].get<int>() == 7;
  });
  ASSERT_TRUE(done) << daemon.output();
  EXPECT_EQ((*done)["sources"][0]["accepted"], 7);
  EXPECT_EQ((*done)["store"]["stored"], 5);
  EXPECT_EQ((*done)["store"]["refused"], 2);
  EXPECT_TRUE(daemon.running());
  EXPECT_THAT(daemon.output(),
              HasSubstr("scan 1: timestamp 10.01 s is not later than 10.02 s of the newest "
                        "stored scan 2"));
  daemon.signal(SIGTERM);
  EXPECT_EQ(daemon.wait(20s), 0) << daemon.output();
}

TEST(EchoslicedFaults, AFaultIsReportedInTheLogWithItsSignalAndABacktrace) {
  // A daemon that dies of a fault says which and where in its log, and exits as the signal
  // would (status 128 + SIGSEGV for a shell, a core dump where enabled). The sanitizers'
  // builds keep their own, better reports.
  if (kInstrumented) GTEST_SKIP() << "the sanitizer reports faults in this build";
  testing::TempDir dir;
  ChildProcess daemon(daemon_args(dir, {"--source", kTcpSource}), dir / "log.txt");
  ASSERT_TRUE(status_when(dir, daemon, [](const json& s) { return s.contains("http"); }))
      << daemon.output();
  daemon.signal(SIGSEGV);
  EXPECT_EQ(daemon.wait(20s), 128 + SIGSEGV) << daemon.output();
  EXPECT_THAT(daemon.output(), HasSubstr("echosliced: fatal signal SEGV, backtrace:"));
  EXPECT_THAT(daemon.output(), HasSubstr("echosliced("));  // a frame in the executable
}

void write_file(const std::filesystem::path& file, const std::string& text) {
  std::ofstream(file, std::ios::trunc) << text;
}

TEST(EchoslicedFaults, AReloadWithABadFileKeepsTheConfigurationInForceAndSaysWhy) {
  testing::TempDir dir;
  const auto config = dir / "echosliced.toml";
  write_file(config, "[light]\ntilt = 30.0\n");
  ChildProcess daemon(daemon_args(dir, {"--config", config.string()}), dir / "log.txt");
  const auto tilt_is = [](double tilt) {
    return [tilt](const json& s) { return s["controls"]["light.tilt"] == tilt; };
  };
  ASSERT_TRUE(status_when(dir, daemon, tilt_is(30.0))) << daemon.output();

  // A typo'd value: refused with the file, line and key; the running settings stay.
  write_file(config, "[light]\n\ntilt = \"steep\"\n");
  daemon.signal(SIGHUP);
  const auto refused =
      status_when(dir, daemon, [](const json& s) { return s["reload"]["failed"] == 1; });
  ASSERT_TRUE(refused) << daemon.output();
  const std::string why = (*refused)["reload"]["last_error"];
  EXPECT_THAT(why, HasSubstr("echosliced.toml:3: light.tilt"));
  EXPECT_EQ((*refused)["controls"]["light.tilt"], 30.0);
  EXPECT_EQ((*refused)["reload"]["applied"], 0);
  EXPECT_THAT(daemon.output(), HasSubstr("reload refused, the configuration in force stays"));

  // A file that is gone: refused too, the daemon runs on.
  std::filesystem::remove(config);
  daemon.signal(SIGHUP);
  ASSERT_TRUE(status_when(dir, daemon, [](const json& s) { return s["reload"]["failed"] == 2; }))
      << daemon.output();

  // A good file: its render settings are in force and a frame is rendered with them; a key
  // that needs a restart is named and keeps its running value.
  write_file(config, "[light]\ntilt = 50.0\n[http]\nmax_clients = 3\n");
  daemon.signal(SIGHUP);
  const auto applied = status_when(dir, daemon, [](const json& s) {
    return s["reload"]["applied"] == 1 && s["controls"]["light.tilt"] == 50.0 &&
           s["frames"]["settings_version"] == s["controls"]["version"];
  });
  ASSERT_TRUE(applied) << daemon.output();
  EXPECT_THAT(daemon.output(), HasSubstr("[http] changed, which take effect only at a restart"));
  daemon.signal(SIGTERM);
  EXPECT_EQ(daemon.wait(30s), 0) << daemon.output();
}

}  // namespace
}  // namespace echoslice
