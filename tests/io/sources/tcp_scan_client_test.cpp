// The connecting TCP source on loopback: it waits for a server that is not up yet, takes its
// scans in order and bit-exact, counts a connection broken mid-frame as truncated, and
// reconnects to take what the server sends next.

#include <chrono>
#include <thread>
#include <utility>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <boost/asio.hpp>

#include "clients/source_waits.hpp"
#include "echoslice/io/sources/tcp_scan_client.hpp"
#include "reference/scan_factory.hpp"

namespace echoslice::io {
namespace {

using boost::asio::ip::tcp;
using ::testing::HasSubstr;
using namespace std::chrono_literals;

Scan scan_number(std::uint64_t n) {
  Scan scan = testing::make_scan(64, 48);
  scan.sequence = n;
  scan.timestamp_s = 3.0 + static_cast<double>(n);
  scan.pixels[5] = static_cast<std::uint8_t>(3 * n);
  return scan;
}

using testing::eventually;
using testing::take;

std::uint16_t free_port() {
  boost::asio::io_context context;
  tcp::acceptor probe(context, {boost::asio::ip::make_address("127.0.0.1"), 0});
  return probe.local_endpoint().port();
}

TEST(TcpScanClient, WaitsForTheServerThenTakesItsScansInOrderAndBitExact) {
  const std::uint16_t port = free_port();
  ScanQueue queue(64);
  TcpClientOptions options{"127.0.0.1", port, 20ms, {}};
  TcpScanClient client(options, queue);
  std::this_thread::sleep_for(100ms);  // refused a few times by now
  EXPECT_FALSE(client.connected());
  EXPECT_THAT(client.description(), HasSubstr("connecting: "));

  boost::asio::io_context context;
  tcp::acceptor acceptor(context, {boost::asio::ip::make_address("127.0.0.1"), port});
  tcp::socket peer = acceptor.accept();
  for (std::uint64_t n = 0; n < 10; ++n)
    boost::asio::write(peer, boost::asio::buffer(encode_scan(scan_number(n))));
  const std::vector<Scan> scans = take(queue, 10);
  ASSERT_EQ(scans.size(), 10u);
  for (std::uint64_t n = 0; n < 10; ++n) {
    EXPECT_EQ(scans[n].sequence, n);
    EXPECT_EQ(scans[n].pixels, scan_number(n).pixels);
  }
  EXPECT_TRUE(client.connected());
  EXPECT_THAT(client.description(), HasSubstr("(connected)"));
  EXPECT_EQ(client.counters().connections.load(), 1u);
}

TEST(TcpScanClient, ABrokenConnectionCountsTheCutFrameAndTheNextConnectionIsTaken) {
  const std::uint16_t port = free_port();
  boost::asio::io_context context;
  tcp::acceptor acceptor(context, {boost::asio::ip::make_address("127.0.0.1"), port});
  ScanQueue queue(64);
  TcpScanClient client({"127.0.0.1", port, 20ms, {}}, queue);
  {
    tcp::socket peer = acceptor.accept();
    boost::asio::write(peer, boost::asio::buffer(encode_scan(scan_number(1))));
    const auto cut = encode_scan(scan_number(2));
    boost::asio::write(peer, boost::asio::buffer(cut.data(), cut.size() / 2));
  }  // the server dies mid-frame
  ASSERT_TRUE(
      eventually([&] { return client.counters().rejected_for(FrameRejection::Truncated) == 1; }));
  {
    tcp::socket peer = acceptor.accept();  // the client comes back
    boost::asio::write(peer, boost::asio::buffer(encode_scan(scan_number(3))));
    const std::vector<Scan> scans = take(queue, 2);
    ASSERT_EQ(scans.size(), 2u);
    EXPECT_EQ(scans[0].sequence, 1u);
    EXPECT_EQ(scans[1].sequence, 3u);
  }
  EXPECT_EQ(client.counters().connections.load(), 2u);
  EXPECT_EQ(client.counters().accepted.load(), 2u);
}

TEST(TcpScanClient, StopsPromptlyWhileRetrying) {
  ScanQueue queue(1);
  auto client =
      std::make_unique<TcpScanClient>(TcpClientOptions{"127.0.0.1", free_port(), 10s, {}}, queue);
  std::this_thread::sleep_for(50ms);
  const auto begin = std::chrono::steady_clock::now();
  client.reset();
  EXPECT_LT(std::chrono::steady_clock::now() - begin, 1s);
}

}  // namespace
}  // namespace echoslice::io
