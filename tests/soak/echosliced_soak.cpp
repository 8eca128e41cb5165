// The soak test (issue 10; docs/reliability.md): echosliced, the real executable, fed 60
// reference-sized scans a second over TCP while 8 MJPEG clients take every frame, for a set
// time; then it is stopped with SIGTERM. It passes when
//   - resident memory at the end is within 5 % of what it was after the warm-up,
//   - no client waited longer than two frame periods between frames,
//   - every scan sent was accepted and stored, none rejected, each shown in a frame,
//   - the daemon exited with status 0.
// Usage: echosliced_soak [SECONDS (default 600)] [--json FILE]. It stops itself.

#include <signal.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <regex>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "clients/http_client.hpp"
#include "clients/scan_sender.hpp"
#include "fixtures/temp_dir.hpp"
#include "process/child_process.hpp"

namespace {

using namespace echoslice;
using nlohmann::json;
using Clock = std::chrono::steady_clock;

constexpr double kScanRateHz = 60.0;
constexpr int kClients = 8;
constexpr double kFrameRateHz = 10.0;  // daemon.max_frame_rate_hz: a 100 ms period
constexpr double kMaxGapPeriods = 2.0;
constexpr double kMaxDrift = 0.05;

std::optional<json> read_status(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) return std::nullopt;
  try {
    return json::parse(in);
  } catch (const json::exception&) {
    return std::nullopt;
  }
}

double mib(std::uint64_t bytes) { return static_cast<double>(bytes) / 1048576.0; }

double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

// One MJPEG client: the arrival time of each part, the longest wait between two.
struct StreamClient {
  std::atomic<std::uint64_t> parts{0};
  std::atomic<double> longest_gap_s{0.0};
  std::atomic<bool> broke{false};
  std::thread thread;

  void run(std::uint16_t port, const std::atomic<bool>& stop) {
    echoslice::testing::HttpClient client(port);
    client.set_timeout(std::chrono::seconds(10));
    if (client.send_get("/stream.mjpg") || client.read_stream_head().status != 200) {
      broke.store(true);
      return;
    }
    std::optional<Clock::time_point> previous;
    while (!stop.load()) {
      if (!client.read_part("echosliceframe")) {
        if (!stop.load()) broke.store(true);
        return;
      }
      const auto now = Clock::now();
      if (previous) {
        const double gap = std::chrono::duration<double>(now - *previous).count();
        if (gap > longest_gap_s.load()) longest_gap_s.store(gap);
      }
      previous = now;
      parts.fetch_add(1);
    }
  }
};

}  // namespace

int main(int argc, char** argv) {
  double duration_s = 600.0;
  std::string json_file;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--json" && i + 1 < argc) {
      json_file = argv[++i];
    } else if (arg == "--help" || arg == "-h") {
      std::printf(
          "usage: echosliced_soak [SECONDS] [--json FILE]\n"
          "Runs echosliced for SECONDS (default 600) at %.0f scans/s (434x343 u8 over TCP) with %d "
          "MJPEG clients, then stops it with SIGTERM. Fails (exit 1) on memory drift > %.0f %% "
          "after the warm-up, a frame gap > %.0f frame periods, a scan not accounted for, or "
          "an unclean exit.\n",
          kScanRateHz, kClients, 100 * kMaxDrift, kMaxGapPeriods);
      return 0;
    } else {
      char* end = nullptr;
      duration_s = std::strtod(arg.c_str(), &end);
      if (end == arg.c_str() || *end != '\0' || !(duration_s >= 20.0)) {
        std::fprintf(stderr, "echosliced_soak: SECONDS must be a number ≥ 20, not \"%s\"\n",
                     arg.c_str());
        return 2;
      }
    }
  }
  // Warm-up: the store fills (256 scans: 4.3 s) and the allocators reach their working set.
  const double warm_up_s = std::min(60.0, 0.25 * duration_s);

  echoslice::testing::TempDir dir;
  const auto status_file = dir / "status.json";
  // Frames small enough that one renders well inside the period on llvmpipe with 2 cores
  // shared with the sender and the clients: the test is about the pipeline over time.
  // clang-format off
  echoslice::testing::ChildProcess daemon({ECHOSLICED_PATH,
      "--source", R"({type = "tcp", listen = "127.0.0.1:0"})",
      "--set", "render.width=160", "--set", "render.height=96", "--set", "render.planes=32",
      "--set", "daemon.max_frame_rate_hz=" + std::to_string(kFrameRateHz),
      "--set", "daemon.status_interval_s=0.5",
      "--set", "output.frame_file=" + (dir / "frame.png").string(),
      "--set", "output.status_file=" + status_file.string(),
      "--set", "http.listen=127.0.0.1:0", "--set", "http.max_clients=16"},
      dir / "echosliced.log");
  // clang-format on

  std::optional<json> status;
  const auto started = Clock::now();
  while (seconds_since(started) < 60.0 && daemon.running()) {
    status = read_status(status_file);
    if (status && status->contains("http")) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  if (!status || !status->contains("http")) {
    std::fprintf(stderr, "echosliced_soak: the daemon did not start:\n%s\n",
                 daemon.output().c_str());
    return 1;
  }
  std::smatch match;
  const std::string source = (*status)["sources"][0]["source"];
  const std::string url = (*status)["http"]["url"];
  if (!std::regex_search(source, match, std::regex(R"(127\.0\.0\.1:(\d+))"))) return 1;
  const auto scan_port = static_cast<std::uint16_t>(std::stoi(match[1]));
  if (!std::regex_search(url, match, std::regex(R"(127\.0\.0\.1:(\d+))"))) return 1;
  const auto http_port = static_cast<std::uint16_t>(std::stoi(match[1]));

  const auto expected_scans = static_cast<std::uint64_t>(duration_s * kScanRateHz);
  std::atomic<bool> stop_clients{false};
  std::vector<StreamClient> clients(kClients);
  for (StreamClient& client : clients)
    client.thread = std::thread([&] { client.run(http_port, stop_clients); });
  const auto begin = Clock::now();
  echoslice::testing::ScanSender sender(scan_port, expected_scans, kScanRateHz);

  std::uint64_t rss_after_warm_up = 0;
  std::uint64_t rss_peak = 0;
  std::uint64_t rss_last = 0;
  double next_report = 0.0;
  while (!sender.finished() && daemon.running()) {
    std::this_thread::sleep_for(std::chrono::milliseconds(250));
    const double t = seconds_since(begin);
    rss_last = echoslice::testing::resident_bytes(daemon.pid());
    if (t >= warm_up_s) {
      if (rss_after_warm_up == 0) rss_after_warm_up = rss_last;
      rss_peak = std::max(rss_peak, rss_last);
    }
    if (t >= next_report) {  // progress, for a run of ten minutes
      std::printf("soak: %5.0f s of %.0f, %llu scans sent, RSS %.1f MiB\n", t, duration_s,
                  static_cast<unsigned long long>(sender.sent()), mib(rss_last));
      std::fflush(stdout);
      next_report += std::max(10.0, duration_s / 20);
    }
  }
  const double send_s = seconds_since(begin);
  // Every scan in the store and in a frame, then the stop.
  const auto settle = Clock::now();
  while (seconds_since(settle) < 30.0 && daemon.running()) {
    status = read_status(status_file);
    if (status && (*status)["store"]["stored"] == sender.sent() &&
        (*status)["frames"]["rendered"].get<std::uint64_t>() +
                (*status)["frames"]["scans_without_own_frame"].get<std::uint64_t>() ==
            sender.sent())
      break;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  stop_clients.store(true);
  daemon.signal(SIGTERM);
  const auto exit_status = daemon.wait(std::chrono::seconds(30));
  for (StreamClient& client : clients) client.thread.join();
  status = read_status(status_file);

  double longest_gap_s = 0.0;
  std::uint64_t fewest_parts = ~0ull;
  int broken = 0;
  for (const StreamClient& client : clients) {
    longest_gap_s = std::max(longest_gap_s, client.longest_gap_s.load());
    fewest_parts = std::min(fewest_parts, client.parts.load());
    broken += client.broke.load() ? 1 : 0;
  }
  const double drift =
      rss_after_warm_up > 0
          ? static_cast<double>(rss_last) / static_cast<double>(rss_after_warm_up) - 1.0
          : 1.0;
  const double max_gap_s = kMaxGapPeriods / kFrameRateHz;
  const std::uint64_t accepted =
      status ? (*status)["sources"][0]["accepted"].get<std::uint64_t>() : 0;
  const std::uint64_t stored = status ? (*status)["store"]["stored"].get<std::uint64_t>() : 0;
  const std::uint64_t rejected =
      status ? (*status)["sources"][0]["rejected"].get<std::uint64_t>() : 0;
  const std::uint64_t frames = status ? (*status)["frames"]["rendered"].get<std::uint64_t>() : 0;
  const std::uint64_t later =
      status ? (*status)["frames"]["scans_without_own_frame"].get<std::uint64_t>() : 0;

  std::vector<std::string> failures;
  if (exit_status != 0) failures.push_back("the daemon's exit status was not 0");
  if (sender.sent() != expected_scans) failures.push_back("the sender could not send every scan");
  if (accepted != sender.sent() || stored != sender.sent() || rejected != 0)
    failures.push_back("scans not accounted for (sent, accepted, stored, rejected differ)");
  if (frames + later != stored) failures.push_back("stored scans not shown in any frame");
  if (std::abs(drift) > kMaxDrift) failures.push_back("resident memory drifted more than 5 %");
  if (longest_gap_s > max_gap_s) failures.push_back("a client waited more than two frame periods");
  if (broken > 0) failures.push_back("a client's stream broke");

  std::printf(
      "soak: %.0f s at %.0f scans/s, %d MJPEG clients, frames at most %.0f/s\n"
      "  scans: %llu sent, %llu accepted, %llu stored, %llu rejected; %llu frames, %llu scans "
      "shown only in a later frame\n"
      "  memory: %.1f MiB after the %.0f s warm-up, %.1f MiB at the end (drift %+.2f %%, "
      "bound ±%.0f %%), peak %.1f MiB\n"
      "  frames: longest gap at a client %.0f ms (bound %.0f ms); fewest parts at a client %llu\n"
      "  exit status %d\n",
      send_s, kScanRateHz, kClients, kFrameRateHz, static_cast<unsigned long long>(sender.sent()),
      static_cast<unsigned long long>(accepted), static_cast<unsigned long long>(stored),
      static_cast<unsigned long long>(rejected), static_cast<unsigned long long>(frames),
      static_cast<unsigned long long>(later), mib(rss_after_warm_up), warm_up_s, mib(rss_last),
      100 * drift, 100 * kMaxDrift, mib(rss_peak), 1e3 * longest_gap_s, 1e3 * max_gap_s,
      static_cast<unsigned long long>(fewest_parts), exit_status.value_or(-1));
  for (const std::string& failure : failures) std::printf("soak FAILED: %s\n", failure.c_str());
  if (!json_file.empty()) {
    std::ofstream(json_file) << json{{"duration_s", send_s},
                                     {"scan_rate_hz", kScanRateHz},
                                     {"clients", kClients},
                                     {"scans_sent", sender.sent()},
                                     {"accepted", accepted},
                                     {"stored", stored},
                                     {"rejected", rejected},
                                     {"frames", frames},
                                     {"scans_without_own_frame", later},
                                     {"rss_after_warm_up_bytes", rss_after_warm_up},
                                     {"rss_end_bytes", rss_last},
                                     {"rss_peak_bytes", rss_peak},
                                     {"rss_drift", drift},
                                     {"longest_gap_ms", 1e3 * longest_gap_s},
                                     {"exit_status", exit_status.value_or(-1)},
                                     {"failures", failures}}
                                    .dump(2)
                             << "\n";
  }
  if (!failures.empty()) {
    // The last lines, or from a fault's report on (its backtrace, crash_report.hpp).
    const std::string log = daemon.output();
    const std::size_t fault = log.find("echosliced: fatal signal");
    const std::size_t from = fault != std::string::npos ? fault
                             : log.size() > 4000    ? log.size() - 4000
                                                    : 0;
    std::printf("daemon log (%s):\n%s\n", fault != std::string::npos ? "its fault" : "last lines",
                log.substr(from, 12000).c_str());
    return 1;
  }
  return 0;
}
