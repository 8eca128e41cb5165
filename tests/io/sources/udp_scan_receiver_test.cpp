// The UDP scan source on loopback: real sockets, real datagrams. Scans arrive in order and
// bit-exact however they are cut; a scan missing a fragment is dropped alone and counted;
// duplicated and reordered fragments reassemble; bad datagrams and bad frames inside
// fragments are counted by reason with the scans around them kept.

#include <chrono>
#include <cstring>
#include <mutex>
#include <thread>
#include <utility>

#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <boost/asio.hpp>

#include "clients/source_waits.hpp"
#include "echoslice/io/sources/udp_scan_receiver.hpp"
#include "echoslice/io/wire/udp_fragments.hpp"
#include "echoslice/io/wire/udp_scan_sender.hpp"
#include "reference/scan_factory.hpp"

namespace echoslice::io {
namespace {

using boost::asio::ip::udp;
using ::testing::HasSubstr;

Scan scan_number(std::uint64_t n) {
  Scan scan = testing::make_scan(434, 343);
  scan.sequence = n;
  scan.timestamp_s = 10.0 + static_cast<double>(n);
  scan.pixels[0] = static_cast<std::uint8_t>(n);
  return scan;
}

// A fragment written field by field from docs/protocol.md, independently of fragment_frame.
std::vector<std::uint8_t> fragment(std::uint32_t scan_id, std::uint32_t index, std::uint32_t count,
                                   std::uint32_t frame_bytes, std::uint32_t offset,
                                   std::span<const std::uint8_t> payload,
                                   std::uint16_t version = 1) {
  std::vector<std::uint8_t> d = {'E', 'S', 'L', 'U'};
  auto put = [&](auto value) {
    for (std::size_t i = 0; i < sizeof(value); ++i) {
      d.push_back(static_cast<std::uint8_t>((value >> (8 * i)) & 0xffu));
    }
  };
  put(version);
  put(std::uint16_t{0});
  put(scan_id);
  put(index);
  put(count);
  put(frame_bytes);
  put(offset);
  d.insert(d.end(), payload.begin(), payload.end());
  return d;
}

// A raw sender: one socket, so one sender endpoint as the receiver sees it.
struct Client {
  boost::asio::io_context context;
  udp::socket socket{context, udp::endpoint(udp::v4(), 0)};
  udp::endpoint to;
  explicit Client(std::uint16_t port) : to(boost::asio::ip::make_address("127.0.0.1"), port) {}
  void send(const std::vector<std::uint8_t>& datagram) {
    socket.send_to(boost::asio::buffer(datagram), to);
  }
  std::string name() const { return fmt::format("127.0.0.1:{}", socket.local_endpoint().port()); }
};

using testing::Reports;

using testing::eventually;
using testing::take;

void expect_scans(const std::vector<Scan>& scans, const std::vector<std::uint64_t>& numbers) {
  ASSERT_EQ(scans.size(), numbers.size());
  for (std::size_t i = 0; i < numbers.size(); ++i) {
    const Scan expected = scan_number(numbers[i]);
    EXPECT_EQ(scans[i].sequence, numbers[i]);
    EXPECT_EQ(scans[i].timestamp_s, expected.timestamp_s);
    EXPECT_EQ(scans[i].pixels, expected.pixels) << "scan " << numbers[i];
  }
}

TEST(UdpFragments, TheHeaderIsLaidOutAsDocumented) {
  const std::vector<std::uint8_t> frame = encode_scan(scan_number(1));
  const auto datagrams = fragment_frame(frame, 0x01020304u, 60000);
  const auto count = static_cast<std::uint32_t>((frame.size() + 59971) / 59972);
  ASSERT_EQ(datagrams.size(), count);
  const auto frame_bytes = static_cast<std::uint32_t>(frame.size());
  for (std::uint32_t i = 0; i < count; ++i) {
    const std::uint32_t offset = i * 59972u;
    const std::size_t size = std::min<std::size_t>(59972, frame.size() - offset);
    EXPECT_EQ(datagrams[i], fragment(0x01020304u, i, count, frame_bytes, offset,
                                     std::span(frame).subspan(offset, size)))
        << "fragment " << i;
  }
}

TEST(UdpScanReceiver, ScansArriveInOrderAndBitExact) {
  ScanQueue queue(64);  // UDP cannot hold a sender back: room for every scan
  UdpScanReceiver receiver("127.0.0.1", 0, queue);
  EXPECT_GT(receiver.port(), 0);
  EXPECT_EQ(receiver.description(), fmt::format("udp listen 127.0.0.1:{}", receiver.port()));
  UdpScanSender sender("127.0.0.1", receiver.port());
  for (std::uint64_t n = 1; n <= 50; ++n) {
    // One scan ahead of the receiver at most: a receive buffer the kernel caps small
    // (net.core.rmem_max 212992 by default, unprivileged) must not decide this test; bursts
    // are the next test's.
    ASSERT_TRUE(eventually([&] { return receiver.counters().accepted.load() + 1 >= n; }));
    ASSERT_TRUE(sender.send(scan_number(n)).ok());
  }
  const std::vector<Scan> scans = take(queue, 50);
  std::vector<std::uint64_t> numbers;
  for (std::uint64_t n = 1; n <= 50; ++n) numbers.push_back(n);
  expect_scans(scans, numbers);
  // 434 × 343 u8 pixels and ~220 bytes of header: three 60 000-byte datagrams a scan.
  EXPECT_EQ(sender.datagrams_sent(), 150u);
  EXPECT_EQ(receiver.counters().accepted.load(), 50u);
  EXPECT_EQ(receiver.counters().rejected_total(), 0u);
  EXPECT_EQ(receiver.counters().connections.load(), 1u);
  EXPECT_EQ(receiver.counters().bytes.load(), sender.bytes_sent());
}

TEST(UdpScanReceiver, ABurstOfFiftyScansIsAbsorbedByTheReceiveBuffer) {
  ScanQueue queue(64);
  UdpScanReceiver receiver("127.0.0.1", 0, queue);
  // 50 × 149 KB sent without a pause outrun the receiver; what it has not read waits in the
  // socket buffer. Linux reports twice what it grants: 8 MiB reported is 4 MiB of datagrams.
  if (receiver.receive_buffer_bytes() < (8u << 20)) {
    GTEST_SKIP() << "the kernel granted a receive buffer of " << receiver.receive_buffer_bytes()
                 << " bytes (net.core.rmem_max); a burst of 50 scans needs 8 MiB";
  }
  UdpScanSender sender("127.0.0.1", receiver.port());
  for (std::uint64_t n = 1; n <= 50; ++n) ASSERT_TRUE(sender.send(scan_number(n)).ok());
  const std::vector<Scan> scans = take(queue, 50);
  std::vector<std::uint64_t> numbers;
  for (std::uint64_t n = 1; n <= 50; ++n) numbers.push_back(n);
  expect_scans(scans, numbers);
  EXPECT_EQ(receiver.counters().rejected_total(), 0u);
}

TEST(UdpScanReceiver, ScansCutIntoLanSizedDatagramsReassemble) {
  ScanQueue queue(16);
  UdpScanReceiver receiver("127.0.0.1", 0, queue);
  UdpScanSender sender("127.0.0.1", receiver.port(), {.datagram_bytes = 1400});
  for (std::uint64_t n = 1; n <= 5; ++n) {
    // One scan ahead at most, as above: 108 datagrams a scan.
    ASSERT_TRUE(eventually([&] { return receiver.counters().accepted.load() + 1 >= n; }));
    ASSERT_TRUE(sender.send(scan_number(n)).ok());
  }
  expect_scans(take(queue, 5), {1, 2, 3, 4, 5});
  EXPECT_EQ(receiver.counters().rejected_total(), 0u);
}

TEST(UdpScanReceiver, AMissingFragmentDropsOnlyThatScan) {
  ScanQueue queue(16);
  Reports reports;
  UdpScanReceiver receiver("127.0.0.1", 0, queue, {}, reports.callback());
  Client client(receiver.port());
  for (std::uint32_t n = 1; n <= 3; ++n) {
    const auto datagrams = fragment_frame(encode_scan(scan_number(n)), 100 + n, 60000);
    ASSERT_EQ(datagrams.size(), 3u);
    for (std::size_t i = 0; i < datagrams.size(); ++i) {
      if (n == 2 && i == 1) continue;  // lost on the way
      client.send(datagrams[i]);
    }
  }
  expect_scans(take(queue, 2), {1, 3});
  // Scan 102 is given up when 103 completes, not after the timeout.
  ASSERT_TRUE(eventually(
      [&] { return receiver.counters().rejected_for(FrameRejection::FragmentLost) == 1; }));
  EXPECT_EQ(receiver.counters().rejected_total(), 1u);
  const auto rejected = reports.get();
  ASSERT_EQ(rejected.size(), 1u);
  EXPECT_THAT(rejected[0].message,
              HasSubstr("udp " + client.name() + ": scan 102: 2 of 3 fragments"));
  EXPECT_THAT(rejected[0].message, HasSubstr("scan 103 completed after it"));
}

TEST(UdpScanReceiver, AScanOvertakenByANewerOneIsDroppedNotHandedOverLate) {
  ScanQueue queue(16);
  Reports reports;
  UdpScanReceiver receiver("127.0.0.1", 0, queue, {}, reports.callback());
  Client client(receiver.port());
  for (const auto& d : fragment_frame(encode_scan(scan_number(2)), 21, 60000)) client.send(d);
  for (const auto& d : fragment_frame(encode_scan(scan_number(1)), 20, 60000)) client.send(d);
  for (const auto& d : fragment_frame(encode_scan(scan_number(3)), 22, 60000)) client.send(d);
  expect_scans(take(queue, 2), {2, 3});
  ASSERT_TRUE(eventually(
      [&] { return receiver.counters().rejected_for(FrameRejection::FragmentLost) == 1; }));
  EXPECT_EQ(receiver.counters().rejected_total(), 1u);
  const auto rejected = reports.get();
  ASSERT_EQ(rejected.size(), 1u);
  EXPECT_THAT(rejected[0].message,
              HasSubstr("scan 20: its first fragment came after scan 21 completed"));
}

TEST(UdpScanReceiver, DuplicatedAndReorderedFragmentsReassemble) {
  ScanQueue queue(16);
  UdpScanReceiver receiver("127.0.0.1", 0, queue, {}, {}, {.reassembly = {.timeout_s = 0.1}});
  Client client(receiver.port());
  const auto datagrams = fragment_frame(encode_scan(scan_number(1)), 7, 20000);
  ASSERT_EQ(datagrams.size(), 8u);
  for (std::size_t i = datagrams.size(); i-- > 0;) {
    client.send(datagrams[i]);
    client.send(datagrams[i]);
  }
  client.send(datagrams[3]);  // after the scan completed: ignored, not a new scan to lose
  expect_scans(take(queue, 1), {1});
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // thrice the timeout
  for (const auto& d : fragment_frame(encode_scan(scan_number(2)), 8, 20000)) client.send(d);
  expect_scans(take(queue, 1), {2});
  EXPECT_EQ(receiver.counters().accepted.load(), 2u);
  EXPECT_EQ(receiver.counters().rejected_total(), 0u);
}

TEST(UdpScanReceiver, AScanWhoseFragmentsStopIsLostAfterTheTimeout) {
  ScanQueue queue(16);
  Reports reports;
  UdpScanReceiver receiver("127.0.0.1", 0, queue, {}, reports.callback(),
                           {.reassembly = {.timeout_s = 0.2}});
  Client client(receiver.port());
  const auto datagrams = fragment_frame(encode_scan(scan_number(1)), 41, 60000);
  client.send(datagrams[0]);
  client.send(datagrams[1]);
  ASSERT_TRUE(eventually(
      [&] { return receiver.counters().rejected_for(FrameRejection::FragmentLost) == 1; }));
  const auto rejected = reports.get();
  ASSERT_EQ(rejected.size(), 1u);
  EXPECT_THAT(rejected[0].message, HasSubstr("scan 41: 2 of 3 fragments"));
  EXPECT_THAT(rejected[0].message, HasSubstr("not complete 0.2 s after its first fragment"));
  // Its last fragment, late, is ignored.
  client.send(datagrams[2]);
  for (const auto& d : fragment_frame(encode_scan(scan_number(2)), 42, 60000)) client.send(d);
  expect_scans(take(queue, 1), {2});
  EXPECT_EQ(receiver.counters().rejected_total(), 1u);
}

TEST(UdpScanReceiver, TooManyScansInReassemblyDropTheOldest) {
  ScanQueue queue(16);
  Reports reports;
  UdpScanReceiver receiver("127.0.0.1", 0, queue, {}, reports.callback(),
                           {.reassembly = {.max_scans_per_sender = 2}});
  Client client(receiver.port());
  for (std::uint32_t id = 1; id <= 3; ++id) {
    client.send(fragment_frame(encode_scan(scan_number(id)), id, 60000)[0]);
  }
  ASSERT_TRUE(eventually(
      [&] { return receiver.counters().rejected_for(FrameRejection::FragmentLost) == 1; }));
  const auto rejected = reports.get();
  ASSERT_EQ(rejected.size(), 1u);
  EXPECT_THAT(rejected[0].message, HasSubstr("scan 1: 1 of 3 fragments"));
  EXPECT_THAT(rejected[0].message, HasSubstr("more than 2 of the sender's scans in reassembly"));
}

TEST(UdpScanReceiver, BadDatagramsAreCountedByReasonAndTheScansAroundThemKept) {
  ScanQueue queue(16);
  Reports reports;
  UdpScanReceiver receiver("127.0.0.1", 0, queue, {}, reports.callback());
  Client client(receiver.port());
  const std::vector<std::uint8_t> bytes(100, 0x5a);
  for (const auto& d : fragment_frame(encode_scan(scan_number(1)), 1, 60000)) client.send(d);
  client.send({'n', 'o', 'i', 's', 'e'});
  client.send({'E', 'S', 'L', 'U', 1, 0, 0});                           // header cut short
  client.send(fragment(9, 3, 3, 100, 0, std::span(bytes).first(10)));   // index ≥ count
  client.send(fragment(9, 0, 1, 100, 95, std::span(bytes).first(10)));  // past the frame's end
  client.send(fragment(9, 0, 1, 100, 0, std::span(bytes), 2));          // a later version
  for (const auto& d : fragment_frame(encode_scan(scan_number(2)), 2, 60000)) client.send(d);
  expect_scans(take(queue, 2), {1, 2});
  ASSERT_TRUE(eventually([&] { return receiver.counters().rejected_total() == 5; }));
  EXPECT_EQ(receiver.counters().rejected_for(FrameRejection::Garbage), 1u);
  EXPECT_EQ(receiver.counters().rejected_for(FrameRejection::Malformed), 3u);
  EXPECT_EQ(receiver.counters().rejected_for(FrameRejection::BadVersion), 1u);
  const auto rejected = reports.get();
  ASSERT_EQ(rejected.size(), 5u);
  EXPECT_THAT(rejected[0].message, HasSubstr("udp " + client.name() +
                                             ": datagram of 5 bytes "
                                             "without the \"ESLU\" fragment magic"));
  EXPECT_THAT(rejected[1].message, HasSubstr("shorter than the 28-byte fragment header"));
  EXPECT_THAT(rejected[2].message, HasSubstr("scan 9 fragment 3: index 3 of 3 fragments"));
  EXPECT_THAT(rejected[3].message, HasSubstr("10 bytes at frame byte 95 run past"));
  EXPECT_THAT(rejected[4].message, HasSubstr("fragment version 2"));
}

TEST(UdpScanReceiver, ABadChecksumInsideFragmentsIsCountedAndTheNextScanKept) {
  ScanQueue queue(16);
  Reports reports;
  UdpScanReceiver receiver("127.0.0.1", 0, queue, {}, reports.callback());
  Client client(receiver.port());
  auto corrupt = encode_scan(scan_number(1));
  corrupt[kFrameHeaderBytes + 70000] ^= 1;  // in the second fragment
  for (const auto& d : fragment_frame(corrupt, 5, 60000)) client.send(d);
  for (const auto& d : fragment_frame(encode_scan(scan_number(2)), 6, 60000)) client.send(d);
  expect_scans(take(queue, 1), {2});
  ASSERT_TRUE(eventually(
      [&] { return receiver.counters().rejected_for(FrameRejection::BadChecksum) == 1; }));
  EXPECT_EQ(receiver.counters().rejected_total(), 1u);
  const auto rejected = reports.get();
  ASSERT_EQ(rejected.size(), 1u);
  EXPECT_THAT(rejected[0].message, HasSubstr("udp " + client.name() +
                                             ": scan 5: frame byte 0: "
                                             "body CRC-32"));
}

TEST(UdpScanReceiver, AnOversizedFrameLengthIsRefusedBeforeAnythingIsKept) {
  ScanQueue queue(16);
  Reports reports;
  DecoderLimits limits;
  limits.max_body_bytes = 1u << 20;
  UdpScanReceiver receiver("127.0.0.1", 0, queue, limits, reports.callback());
  Client client(receiver.port());
  const std::vector<std::uint8_t> bytes(1000, 0);
  const std::uint32_t limit = (1u << 20) + 16;
  client.send(fragment(3, 0, 2000, limit + 1, 0, bytes));
  client.send(fragment(4, 0, 2000, 0xffffffffu, 0, bytes));
  ASSERT_TRUE(
      eventually([&] { return receiver.counters().rejected_for(FrameRejection::Oversized) == 2; }));
  const auto rejected = reports.get();
  ASSERT_EQ(rejected.size(), 2u);
  EXPECT_THAT(rejected[0].message,
              HasSubstr(fmt::format("scan 3 fragment 0: frame of {} bytes exceeds the limit of {}",
                                    limit + 1, limit)));
  // A frame just within the limit is taken.
  Scan big = testing::make_scan(1000, 1000);
  big.sequence = 9;
  ASSERT_LE(encode_scan(big).size(), limit);
  for (const auto& d : fragment_frame(encode_scan(big), 5, 60000)) client.send(d);
  const auto scans = take(queue, 1);
  ASSERT_EQ(scans.size(), 1u);
  EXPECT_EQ(scans[0].pixels, big.pixels);
}

TEST(UdpScanReceiver, AnAddressItCannotBindIsAStartUpErrorNamingIt) {
  ScanQueue queue(1);
  UdpScanReceiver first("127.0.0.1", 0, queue);
  try {
    UdpScanReceiver second("127.0.0.1", first.port(), queue);
    FAIL() << "bound the same port twice";
  } catch (const std::runtime_error& error) {
    EXPECT_THAT(error.what(), HasSubstr(fmt::format("udp 127.0.0.1:{}", first.port())));
  }
  EXPECT_THROW(UdpScanReceiver("not-an-address", 0, queue), std::runtime_error);
  EXPECT_THROW(UdpScanReceiver("127.0.0.1", 0, queue, {}, {}, {.reassembly = {.timeout_s = 0.0}}),
               std::invalid_argument);
}

TEST(UdpScanSender, RefusesDatagramSizesOutOfRangeAndReportsNobodyListening) {
  EXPECT_THROW(UdpScanSender("127.0.0.1", 9, {.datagram_bytes = 28}), std::invalid_argument);
  EXPECT_THROW(UdpScanSender("127.0.0.1", 9, {.datagram_bytes = 65508}), std::invalid_argument);
  std::uint16_t closed_port = 0;
  {
    ScanQueue queue(1);
    UdpScanReceiver gone("127.0.0.1", 0, queue);
    closed_port = gone.port();
  }
  UdpScanSender sender("127.0.0.1", closed_port);
  // The kernel learns of the closed port from the first datagrams (ICMP) and refuses the next.
  Status status = Success{};
  for (int i = 0; i < 20 && status.ok(); ++i) {
    status = sender.send(scan_number(1));
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  ASSERT_FALSE(status.ok());
  EXPECT_THAT(status.error().message,
              HasSubstr(fmt::format("udp://127.0.0.1:{}: datagrams refused", closed_port)));
}

}  // namespace
}  // namespace echoslice::io
