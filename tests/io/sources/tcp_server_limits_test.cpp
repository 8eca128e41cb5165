// The TCP scan source's limits (issue 20), on loopback with real sockets: connections over
// source.max_connections are closed as they come, a silent connection is closed after
// source.idle_timeout_s, and with the process out of descriptors the acceptor pauses instead
// of spinning, logs once per interval, keeps serving the senders it has, and takes the next
// sender once descriptors free up.

#include <chrono>
#include <mutex>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <boost/asio.hpp>

#include "clients/source_waits.hpp"
#include "echoslice/io/sources/tcp_scan_server.hpp"
#include "process/descriptor_exhaustion.hpp"
#include "reference/scan_factory.hpp"

namespace echoslice::io {
namespace {

using boost::asio::ip::tcp;
using testing::eventually;
using ::testing::HasSubstr;
using testing::take;
using namespace std::chrono_literals;

Scan scan_number(std::uint64_t n) {
  Scan scan = testing::make_scan(16, 12);
  scan.sequence = n;
  scan.timestamp_s = 10.0 + static_cast<double>(n);
  return scan;
}

tcp::socket connect(boost::asio::io_context& context, std::uint16_t port) {
  tcp::socket socket(context);
  socket.connect(tcp::endpoint(boost::asio::ip::make_address("127.0.0.1"), port));
  return socket;
}

void send_scan(tcp::socket& socket, std::uint64_t n) {
  boost::asio::write(socket, boost::asio::buffer(encode_scan(scan_number(n))));
}

// Whether the server closed `socket`: a read sees the end of the stream within `timeout`.
bool closed_by_server(tcp::socket& socket, std::chrono::milliseconds timeout) {
  ::timeval tv{static_cast<time_t>(timeout.count() / 1000),
               static_cast<suseconds_t>(timeout.count() % 1000 * 1000)};
  ::setsockopt(socket.native_handle(), SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  char byte = 0;
  const ssize_t n = ::recv(socket.native_handle(), &byte, 1, 0);
  return n == 0 || (n < 0 && errno == ECONNRESET);
}

// The server's notices, with when they came.
struct Log {
  std::mutex mutex;
  std::vector<std::string> lines;
  std::function<void(const std::string&)> callback() {
    return [this](const std::string& line) {
      std::lock_guard lock(mutex);
      lines.push_back(line);
    };
  }
  std::vector<std::string> matching(const std::string& part) {
    std::lock_guard lock(mutex);
    std::vector<std::string> out;
    for (const std::string& l : lines)
      if (l.find(part) != std::string::npos) out.push_back(l);
    return out;
  }
};

TEST(TcpServerLimits, ConnectionsOverTheLimitAreClosedAsTheyComeAndCounted) {
  ScanQueue queue(16);
  Log log;
  TcpServerOptions options;
  options.max_connections = 2;
  options.log = log.callback();
  TcpScanServer server("127.0.0.1", 0, queue, {}, {}, options);
  boost::asio::io_context context;
  tcp::socket a = connect(context, server.port());
  tcp::socket b = connect(context, server.port());
  send_scan(a, 1);
  send_scan(b, 2);
  ASSERT_EQ(take(queue, 2).size(), 2u);
  tcp::socket c = connect(context, server.port());
  EXPECT_TRUE(closed_by_server(c, 5000ms));
  EXPECT_TRUE(eventually([&] { return server.counters().connections_refused.load() == 1; }));
  EXPECT_EQ(server.counters().connections_open.load(), 2u);
  const auto refused = log.matching("refused");
  ASSERT_EQ(refused.size(), 1u);
  EXPECT_THAT(refused[0], HasSubstr("over source.max_connections = 2"));
  // A place freed is a place taken.
  a.close();
  ASSERT_TRUE(eventually([&] { return server.counters().connections_open.load() == 1; }));
  tcp::socket d = connect(context, server.port());
  send_scan(d, 3);
  const auto scans = take(queue, 1);
  ASSERT_EQ(scans.size(), 1u);
  EXPECT_EQ(scans[0].sequence, 3u);
}

TEST(TcpServerLimits, ASilentConnectionIsClosedAfterTheIdleTimeoutAndASendingOneKept) {
  ScanQueue queue(64);
  Log log;
  TcpServerOptions options;
  options.idle_timeout_s = 0.4;
  options.log = log.callback();
  TcpScanServer server("127.0.0.1", 0, queue, {}, {}, options);
  boost::asio::io_context context;
  tcp::socket silent = connect(context, server.port());
  tcp::socket sending = connect(context, server.port());
  const auto begin = std::chrono::steady_clock::now();
  for (std::uint64_t n = 1; n <= 10; ++n) {  // a scan every 0.1 s for 1 s
    send_scan(sending, n);
    std::this_thread::sleep_for(100ms);
  }
  EXPECT_TRUE(closed_by_server(silent, 5000ms));
  EXPECT_GE(std::chrono::steady_clock::now() - begin, 400ms);
  EXPECT_EQ(take(queue, 10).size(), 10u);
  EXPECT_EQ(server.counters().connections_idle_closed.load(), 1u);
  send_scan(sending, 11);  // still open
  EXPECT_EQ(take(queue, 1).size(), 1u);
  const auto closed = log.matching("silent for 0.4 s");
  ASSERT_EQ(closed.size(), 1u);
  EXPECT_THAT(closed[0], HasSubstr("source.idle_timeout_s"));
}

TEST(TcpServerLimits, OutOfDescriptorsTheAcceptorPausesLogsOncePerIntervalAndRecovers) {
  ECHOSLICE_SKIP_WITHOUT_SPARE_DESCRIPTORS();
  ScanQueue queue(64);
  Log log;
  TcpServerOptions options;
  options.accept = {.pause = 50ms, .log_interval = 500ms};
  options.log = log.callback();
  TcpScanServer server("127.0.0.1", 0, queue, {}, {}, options);
  boost::asio::io_context context;
  tcp::socket served = connect(context, server.port());
  send_scan(served, 1);
  ASSERT_EQ(take(queue, 1).size(), 1u);
  std::optional<tcp::socket> waiting;
  double cpu_s = 0.0;
  {
    testing::DescriptorExhaustion exhausted;
    exhausted.release(1);  // the sender's socket: the server has none left to accept it with
    waiting = connect(context, server.port());  // the kernel completes it into the backlog
    const double cpu_before = testing::process_cpu_seconds();
    const auto begin = std::chrono::steady_clock::now();
    // The sender already connected is served meanwhile.
    for (std::uint64_t n = 2; n <= 5; ++n) {
      send_scan(served, n);
      std::this_thread::sleep_for(500ms);
    }
    const double wall_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
    cpu_s = (testing::process_cpu_seconds() - cpu_before) / wall_s;
    EXPECT_EQ(take(queue, 4).size(), 4u);
    EXPECT_GT(server.counters().accept_failures.load(), 0u);
    EXPECT_EQ(server.counters().connections.load(), 1u);
  }  // descriptors free again
  // Spinning on accept would take a core; 50 ms pauses take a few hundredths of one.
  EXPECT_LT(cpu_s, testing::kPausedAcceptCpuShare) << "CPU share while descriptors were exhausted";
  // About 2 s at one line per 0.5 s: the first at once, then one per interval.
  const auto failures = log.matching("accept failed");
  EXPECT_GE(failures.size(), 3u);
  EXPECT_LE(failures.size(), 6u);
  for (const std::string& line : failures) {
    EXPECT_THAT(line, HasSubstr("tcp listen 127.0.0.1:"));
    EXPECT_THAT(line, HasSubstr("pausing 50 ms"));
  }
  // The sender that waited in the backlog is taken and heard.
  ASSERT_TRUE(eventually([&] { return server.counters().connections.load() == 2; }));
  send_scan(*waiting, 6);
  const auto scans = take(queue, 1);
  ASSERT_EQ(scans.size(), 1u);
  EXPECT_EQ(scans[0].sequence, 6u);
  EXPECT_EQ(log.matching("accepting again").size(), 1u);
}

}  // namespace
}  // namespace echoslice::io
