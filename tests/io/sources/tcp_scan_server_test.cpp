// The TCP scan source on loopback: real sockets, real frames. Scans arrive in order and
// bit-exact; bad frames are counted by reason with the scans around them kept; a sender
// that dies mid-frame is counted as truncated and the server keeps listening.

#include <chrono>
#include <mutex>
#include <thread>
#include <utility>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <boost/asio.hpp>

#include "clients/source_waits.hpp"
#include "echoslice/io/sources/tcp_scan_server.hpp"
#include "reference/scan_factory.hpp"

namespace echoslice::io {
namespace {

using boost::asio::ip::tcp;

Scan scan_number(std::uint64_t n) {
  Scan scan = testing::make_scan(434, 343);
  scan.sequence = n;
  scan.timestamp_s = 10.0 + static_cast<double>(n);
  scan.pixels[0] = static_cast<std::uint8_t>(n);
  return scan;
}

void send_all(tcp::socket& socket, const std::vector<std::uint8_t>& bytes) {
  boost::asio::write(socket, boost::asio::buffer(bytes));
}

tcp::socket connect(boost::asio::io_context& context, std::uint16_t port) {
  tcp::socket socket(context);
  socket.connect(tcp::endpoint(boost::asio::ip::make_address("127.0.0.1"), port));
  return socket;
}

using testing::eventually;
using testing::take;

TEST(TcpScanServer, ScansArriveInOrderAndBitExactThroughABoundedQueue) {
  // A queue of 4 for 60 scans: the sender is held back, nothing is dropped.
  ScanQueue queue(4);
  TcpScanServer server("127.0.0.1", 0, queue);
  boost::asio::io_context context;
  tcp::socket socket = connect(context, server.port());
  std::thread sender([&] {
    for (std::uint64_t n = 1; n <= 60; ++n) send_all(socket, encode_scan(scan_number(n)));
    socket.close();
  });
  const std::vector<Scan> scans = take(queue, 60);
  sender.join();
  ASSERT_EQ(scans.size(), 60u);
  for (std::uint64_t n = 1; n <= 60; ++n) {
    const Scan expected = scan_number(n);
    EXPECT_EQ(scans[n - 1].sequence, n);
    EXPECT_EQ(scans[n - 1].pixels, expected.pixels) << "scan " << n;
    EXPECT_EQ(scans[n - 1].timestamp_s, expected.timestamp_s);
  }
  EXPECT_EQ(server.counters().accepted.load(), 60u);
  EXPECT_EQ(server.counters().connections.load(), 1u);
}

TEST(TcpScanServer, BadFramesAreCountedByReasonAndASenderKilledMidFrameIsTruncated) {
  ScanQueue queue(64);
  std::vector<Rejected> reported;
  std::mutex reported_mutex;
  TcpScanServer server("127.0.0.1", 0, queue, {}, [&](const Rejected& r) {
    std::lock_guard lock(reported_mutex);
    reported.push_back(r);
  });
  boost::asio::io_context context;
  {
    tcp::socket socket = connect(context, server.port());
    send_all(socket, encode_scan(scan_number(1)));
    send_all(socket, {'n', 'o', 'i', 's', 'e'});
    send_all(socket, encode_scan(scan_number(2)));
    auto corrupt = encode_scan(scan_number(3));
    corrupt[kFrameHeaderBytes + 200] ^= 1;
    send_all(socket, corrupt);
    send_all(socket, encode_scan(scan_number(4)));
    const auto cut = encode_scan(scan_number(5));
    send_all(socket, std::vector<std::uint8_t>(cut.begin(), cut.begin() + 1000));
    // The sender dies here: the connection closes 1000 bytes into scan 5.
  }
  const std::vector<Scan> first = take(queue, 3);
  ASSERT_EQ(first.size(), 3u);
  EXPECT_EQ(first[0].sequence, 1u);
  EXPECT_EQ(first[1].sequence, 2u);
  EXPECT_EQ(first[2].sequence, 4u);
  ASSERT_TRUE(
      eventually([&] { return server.counters().rejected_for(FrameRejection::Truncated) == 1; }));
  EXPECT_EQ(server.counters().rejected_for(FrameRejection::Garbage), 1u);
  EXPECT_EQ(server.counters().rejected_for(FrameRejection::BadChecksum), 1u);

  // Restarted, it is heard again.
  tcp::socket again = connect(context, server.port());
  send_all(again, encode_scan(scan_number(6)));
  again.close();
  const std::vector<Scan> later = take(queue, 1);
  ASSERT_EQ(later.size(), 1u);
  EXPECT_EQ(later[0].sequence, 6u);
  EXPECT_EQ(server.counters().connections.load(), 2u);
  EXPECT_EQ(server.counters().accepted.load(), 4u);
  std::lock_guard lock(reported_mutex);
  ASSERT_EQ(reported.size(), 3u);
  EXPECT_EQ(reported[2].reason, FrameRejection::Truncated);
}

TEST(TcpScanServer, AnAddressItCannotListenOnIsAStartUpErrorNamingIt) {
  ScanQueue queue(1);
  TcpScanServer first("127.0.0.1", 0, queue);
  try {
    TcpScanServer second("127.0.0.1", first.port(), queue);
    // Some kernels allow a second bind with SO_REUSEADDR only when the first is closed.
    FAIL() << "bound the same port twice";
  } catch (const std::runtime_error& error) {
    EXPECT_NE(std::string(error.what()).find(fmt::format("127.0.0.1:{}", first.port())),
              std::string::npos)
        << error.what();
  }
  EXPECT_THROW(TcpScanServer("not-an-address", 0, queue), std::runtime_error);
}

}  // namespace
}  // namespace echoslice::io

namespace echoslice::io {
namespace {

TEST(TcpScanServer, StoppingOneOfTwoServersOnOneQueueLeavesTheOtherHandingOver) {
  // Several sources share the daemon's queue: stopping one (while its session waits on the
  // full queue) must end only its own wait, not close the queue under the others.
  ScanQueue queue(1);
  TcpScanServer first("127.0.0.1", 0, queue);
  TcpScanServer second("127.0.0.1", 0, queue);
  boost::asio::io_context context;
  tcp::socket to_first = connect(context, first.port());
  send_all(to_first, encode_scan(scan_number(1)));
  send_all(to_first, encode_scan(scan_number(2)));  // waits: the queue holds scan 1
  ASSERT_TRUE(eventually([&] { return first.counters().accepted.load() == 2; }));
  first.stop();  // returns: the blocked hand-over ended by the stop request
  EXPECT_EQ(first.counters().accepted.load(), 1u);  // scan 2 was not handed over
  EXPECT_FALSE(queue.closed());
  EXPECT_EQ(take(queue, 1).front().sequence, 1u);

  tcp::socket to_second = connect(context, second.port());
  for (std::uint64_t n = 3; n <= 5; ++n) send_all(to_second, encode_scan(scan_number(n)));
  const std::vector<Scan> scans = take(queue, 3);
  ASSERT_EQ(scans.size(), 3u);
  EXPECT_EQ(scans[0].sequence, 3u);
  EXPECT_EQ(scans[2].sequence, 5u);
  EXPECT_EQ(second.counters().accepted.load(), 3u);
}

}  // namespace
}  // namespace echoslice::io
