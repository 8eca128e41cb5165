// echosliced's resource limits as a hostile or broken sender meets them (issue 20): idle TCP
// connections by the thousand at the common descriptor limit of 1,024, a flood of UDP
// fragments, and a configuration whose connection limits cannot fit the descriptor limit. The
// daemon is the real executable under prlimit(1); what it did is read back from its status
// file, its HTTP side, its log and /proc.

#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <boost/asio.hpp>
#include <nlohmann/json.hpp>

#include "clients/http_client.hpp"
#include "clients/scan_sender.hpp"
#include "fixtures/temp_dir.hpp"
#include "process/child_process.hpp"
#include "process/daemon_http_port.hpp"
#include "process/echosliced_status.hpp"
#include "reference/reference_wire_encoder.hpp"

namespace echoslice {
namespace {

using nlohmann::json;
using testing::ChildProcess;
using testing::daemon_args;
using ::testing::HasSubstr;
using testing::listening_port;
using testing::status_when;
using namespace std::chrono_literals;
namespace asio = boost::asio;

// The sanitizers' runtimes wake threads of their own: the idle daemon's CPU share is bounded in
// the plain build; everything else in all.
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
constexpr bool kInstrumented = true;
#else
constexpr bool kInstrumented = false;
#endif

// The daemon under a descriptor limit: prlimit(1) sets it and execs echosliced (same pid).
std::vector<std::string> limited(const std::string& nofile, std::vector<std::string> args) {
  args.insert(args.begin(), {"/usr/bin/prlimit", "--nofile=" + nofile, "--"});
  return args;
}

// CPU seconds a process used (user + system), from /proc/PID/stat.
double cpu_seconds(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  // The command name may hold spaces: fields are counted after its closing parenthesis.
  std::istringstream fields(text.substr(text.rfind(')') + 2));
  std::string field;
  std::uint64_t utime = 0, stime = 0;
  for (int i = 3; fields >> field; ++i) {
    if (i == 14) utime = std::stoull(field);
    if (i == 15) {
      stime = std::stoull(field);
      break;
    }
  }
  return static_cast<double>(utime + stime) / static_cast<double>(::sysconf(_SC_CLK_TCK));
}

std::size_t count_lines(const std::string& text, const std::string& part) {
  std::size_t count = 0;
  std::istringstream lines(text);
  for (std::string line; std::getline(lines, line);) count += line.find(part) != std::string::npos;
  return count;
}

TEST(EchoslicedLimits, ElevenHundredIdleConnectionsAtASoftLimitOf1024LeaveTheDaemonServing) {
  // This test holds 1,100 client sockets itself.
  rlimit own{};
  ::getrlimit(RLIMIT_NOFILE, &own);
  if (own.rlim_max != RLIM_INFINITY && own.rlim_max < 2048) {
    GTEST_SKIP() << "the test needs 2048 descriptors; the hard limit here is " << own.rlim_max;
  }
  const rlimit saved = own;
  own.rlim_cur = std::max<rlim_t>(own.rlim_cur, 2048);
  ASSERT_EQ(::setrlimit(RLIMIT_NOFILE, &own), 0);

  testing::TempDir dir;
  ChildProcess daemon(
      limited("1024:1024",
              daemon_args(dir, {"--source", R"({type = "tcp", listen = "127.0.0.1:0"})"})),
      dir / "log.txt");
  const auto started = status_when(dir, daemon, [](const json& s) { return s.contains("http"); });
  ASSERT_TRUE(started) << daemon.output();
  const std::uint16_t scan_port = listening_port(*started);
  const std::uint16_t http_port = testing::http_port(dir, daemon);
  ASSERT_NE(http_port, 0) << daemon.output();
  EXPECT_THAT(daemon.output(), HasSubstr("descriptors: limit 1024"));

  asio::io_context context;
  std::vector<asio::ip::tcp::socket> idle;
  for (int i = 0; i < 1100; ++i) {
    asio::ip::tcp::socket& s = idle.emplace_back(context);
    boost::system::error_code ec;
    s.connect({asio::ip::make_address("127.0.0.1"), scan_port}, ec);
    ASSERT_FALSE(ec) << "connection " << i << ": " << ec.message();
  }
  // All taken off the backlog: 64 kept (source.max_connections), the rest closed as they came.
  const auto settled = status_when(dir, daemon, [](const json& s) {
    return s["sources"][0]["connections"].get<std::uint64_t>() == 1100;
  });
  ASSERT_TRUE(settled) << daemon.output();
  EXPECT_EQ((*settled)["sources"][0]["connections_open"], 64);
  EXPECT_EQ((*settled)["sources"][0]["connections_refused"], 1100 - 64);

  // /health answers within a second, and the daemon idles.
  const double cpu_before = cpu_seconds(daemon.pid());
  const auto wall_before = std::chrono::steady_clock::now();
  for (int i = 0; i < 5; ++i) {
    const auto asked = std::chrono::steady_clock::now();
    testing::HttpClient client(http_port);
    const testing::HttpReply health = client.get("/health");
    const auto took = std::chrono::steady_clock::now() - asked;
    EXPECT_EQ(health.status, 200u) << health.error;
    EXPECT_LT(took, 1s);
    std::this_thread::sleep_for(1s);
  }
  const double share =
      (cpu_seconds(daemon.pid()) - cpu_before) /
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_before).count();
  RecordProperty("cpu_share_permille", static_cast<int>(1000 * share));
  if (!kInstrumented) {
    EXPECT_LT(share, 0.05) << "of a core over 5 s with 1,100 idle connections";
  }

  // Once they close, a new sender is heard.
  idle.clear();
  testing::ScanSender sender(scan_port, 3, 0.0);
  const auto heard = status_when(dir, daemon, [](const json& s) {
    return s["sources"][0]["accepted"].get<std::uint64_t>() == 3;
  });
  EXPECT_TRUE(heard) << daemon.output();
  // Refusals are logged once per interval with their count, not once each.
  EXPECT_LE(count_lines(daemon.output(), "over source.max_connections"), 2u) << daemon.output();
  EXPECT_EQ(count_lines(daemon.output(), "accept failed"), 0u) << daemon.output();
  daemon.signal(SIGTERM);
  EXPECT_EQ(daemon.wait(30s), 0) << daemon.output();
  ::setrlimit(RLIMIT_NOFILE, &saved);
}

// A fragment written from docs/protocol.md's UDP table, its slice `slice_bytes` of 0x5a.
std::vector<std::uint8_t> fragment(std::uint32_t scan_id, std::uint32_t index, std::uint32_t count,
                                   std::uint32_t frame_bytes, std::uint32_t offset,
                                   std::size_t slice_bytes) {
  const std::vector<std::uint8_t> slice(slice_bytes, 0x5a);
  return testing::reference_fragment(scan_id, index, count, frame_bytes, offset, slice);
}

TEST(EchoslicedLimits, AFloodOfUdpFragmentsStaysWithinTheReassemblyBoundAndIsFreedAfterTheTimeout) {
  testing::TempDir dir;
  constexpr std::uint64_t kBound = 1u << 20;
  ChildProcess daemon(
      daemon_args(dir, {"--source",
                        "{type = \"udp\", listen = \"127.0.0.1:0\", reassembly_timeout_s = 1.0, "
                        "max_scans_in_reassembly = 1024, max_reassembly_bytes_per_sender = "
                        "1048576}"}),
      dir / "log.txt");
  const auto started = status_when(dir, daemon, [](const json&) { return true; });
  ASSERT_TRUE(started) << daemon.output();
  asio::io_context context;
  asio::ip::udp::socket socket(context, asio::ip::udp::endpoint(asio::ip::udp::v4(), 0));
  const asio::ip::udp::endpoint to(asio::ip::make_address("127.0.0.1"), listening_port(*started));

  // Issue 20's datagrams: one scan id, 1,500 fragments each claiming frame bytes 0…59,999 of a
  // 60,016-byte frame declared in 60,000 fragments. None can be part of such a frame.
  for (std::uint32_t i = 0; i < 1500; ++i) {
    socket.send_to(asio::buffer(fragment(4242, i, 60000, 60016, 0, 60000)), to);
    if (i % 20 == 19) std::this_thread::sleep_for(5ms);  // within the receive buffer
  }
  const auto overlapping = status_when(dir, daemon, [](const json& s) {
    return s["sources"][0]["rejected_by_reason"].value("malformed", 0) == 1500;
  });
  ASSERT_TRUE(overlapping) << daemon.output();
  EXPECT_EQ((*overlapping)["sources"][0]["reassembly"]["bytes"], 0);

  // 1,500 scans that each could complete (first of 2 fragments of a 60,016-byte frame), never
  // completed: the sender's bound holds them to 1 MiB, the oldest dropped for the newest.
  std::uint64_t most_seen = 0;
  const auto held = [](const json& s) {
    return s["sources"][0]["reassembly"]["bytes"].get<std::uint64_t>();
  };
  for (std::uint32_t id = 0; id < 1500; ++id) {
    socket.send_to(asio::buffer(fragment(id, 0, 2, 60016, 0, 30008)), to);
    if (id % 20 == 19) {
      std::this_thread::sleep_for(5ms);
      if (const auto s = testing::read_status(dir)) most_seen = std::max(most_seen, held(*s));
    }
  }
  // The scans still open after the flood, within the bound, until the timeout.
  const auto holding = status_when(dir, daemon, [&](const json& s) { return held(s) > 0; });
  ASSERT_TRUE(holding) << daemon.output();
  most_seen = std::max(most_seen, held(*holding));
  EXPECT_LE(most_seen, kBound);
  EXPECT_GE(most_seen, 16 * (60016 + 2 * 64)) << "the bound holds 17 such scans";
  // Then the timeout, from each scan's first fragment, frees everything.
  const auto freed = status_when(dir, daemon, [](const json& s) {
    return s["sources"][0]["reassembly"]["bytes"] == 0 &&
           s["sources"][0]["reassembly"]["scans"] == 0 &&
           s["sources"][0]["rejected_by_reason"].value("fragment_lost", 0) > 0;
  });
  ASSERT_TRUE(freed) << daemon.output();
  // Every datagram is accounted for: 1,500 malformed, 1,500 scans lost (bound or timeout).
  const auto all_lost = status_when(dir, daemon, [](const json& s) {
    return s["sources"][0]["rejected_by_reason"].value("fragment_lost", 0) == 1500;
  });
  EXPECT_TRUE(all_lost) << daemon.output();
  daemon.signal(SIGTERM);
  EXPECT_EQ(daemon.wait(30s), 0) << daemon.output();
}

TEST(EchoslicedLimits, ConnectionLimitsThatCannotFitTheDescriptorLimitAreRefusedAtStart) {
  testing::TempDir dir;
  // Defaults: 2 × 64 + 1 for HTTP and 128 reserved, 257 in all.
  ChildProcess refused(limited("200:200", daemon_args(dir, {})), dir / "refused.txt");
  EXPECT_EQ(refused.wait(30s), 2) << refused.output();
  EXPECT_THAT(refused.output(), HasSubstr("may need 257 open at once"));
  EXPECT_THAT(refused.output(), HasSubstr("http.max_clients = 64"));
  EXPECT_THAT(refused.output(), HasSubstr("LimitNOFILE="));
  // With room under the hard limit, the soft one is raised.
  ChildProcess raised(limited("200:4096", daemon_args(dir, {"--run-for", "0.5"})),
                      dir / "raised.txt");
  EXPECT_EQ(raised.wait(60s), 0) << raised.output();
  EXPECT_THAT(raised.output(), HasSubstr("descriptors: soft limit raised from 200 to 257"));
}

}  // namespace
}  // namespace echoslice
