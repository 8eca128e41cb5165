// The USB scan source up to the device boundary (no USB device in CI): device ids parse with
// clear errors; a bulk endpoint's bytes, in 512-byte packets, go through the FrameDecoder as a
// TCP stream's do, an unplug mid-frame counting as truncated; a source for a device that is
// not there starts, says it waits for it, counts nothing, and stops promptly.

#include <algorithm>
#include <chrono>
#include <thread>

#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "echoslice/io/sources/usb_scan_source.hpp"
#include "reference/scan_factory.hpp"

namespace echoslice::io {
namespace {

using ::testing::HasSubstr;
using ::testing::StartsWith;

Scan scan_number(std::uint64_t n) {
  Scan scan = testing::make_scan(64, 48);
  scan.sequence = n;
  scan.timestamp_s = 10.0 + static_cast<double>(n);
  scan.pixels[0] = static_cast<std::uint8_t>(n);
  return scan;
}

void append(std::vector<std::uint8_t>& stream, const std::vector<std::uint8_t>& bytes) {
  stream.insert(stream.end(), bytes.begin(), bytes.end());
}

// What a bulk IN endpoint delivers: the stream in packets of `packet` bytes, the last short.
void feed_in_packets(UsbBulkStream& stream, const std::vector<std::uint8_t>& bytes,
                     std::size_t packet) {
  for (std::size_t at = 0; at < bytes.size(); at += packet) {
    stream.feed(std::span(bytes).subspan(at, std::min(packet, bytes.size() - at)));
  }
}

TEST(UsbDeviceId, ParsesVendorAndProductAsLsusbPrintsThem) {
  const auto id = parse_usb_device_id("1234:abcd");
  ASSERT_TRUE(id.ok()) << id.error().message;
  EXPECT_EQ(id->vendor_id, 0x1234);
  EXPECT_EQ(id->product_id, 0xabcd);
  const auto prefixed = parse_usb_device_id("0x04B4:0x00F1");
  ASSERT_TRUE(prefixed.ok());
  EXPECT_EQ(*prefixed, (UsbDeviceId{0x04b4, 0x00f1}));
  EXPECT_EQ(to_string(UsbDeviceId{0x04b4, 0x00f1}), "04b4:00f1");
  EXPECT_EQ(parse_usb_device_id("4b4:f1").value(), (UsbDeviceId{0x04b4, 0x00f1}));
}

TEST(UsbDeviceId, BadTextIsAnErrorQuotingIt) {
  for (const char* bad : {"", "1234", "1234:", ":abcd", "12345:abcd", "1234:abcde", "12g4:abcd",
                          "1234-abcd", "1234:ab cd", "-123:abcd"}) {
    const auto id = parse_usb_device_id(bad);
    ASSERT_FALSE(id.ok()) << bad;
    EXPECT_THAT(id.error().message, HasSubstr(fmt::format("USB device \"{}\": expected "
                                                          "VENDOR:PRODUCT",
                                                          bad)));
  }
}

TEST(UsbBulkStream, PacketsDecodeAsAStreamAndAnUnplugMidFrameIsTruncated) {
  ScanQueue queue(16);
  SourceCounters counters;
  std::vector<Rejected> reported;
  UsbBulkStream stream("usb 1234:abcd", queue, counters, {},
                       [&](const Rejected& r) { reported.push_back(r); });
  std::vector<std::uint8_t> bytes;
  append(bytes, encode_scan(scan_number(1)));
  append(bytes, {'n', 'o', 'i', 's', 'e'});
  append(bytes, encode_scan(scan_number(2)));
  auto corrupt = encode_scan(scan_number(3));
  corrupt[kFrameHeaderBytes + 1000] ^= 1;
  append(bytes, corrupt);
  append(bytes, encode_scan(scan_number(4)));
  const auto cut = encode_scan(scan_number(5));
  append(bytes, std::vector<std::uint8_t>(cut.begin(), cut.begin() + 1000));
  feed_in_packets(stream, bytes, 512);  // high-speed bulk packets
  stream.end();                         // unplugged 1000 bytes into scan 5

  const std::vector<Scan> scans = queue.take_all();
  ASSERT_EQ(scans.size(), 3u);
  const std::uint64_t expected_numbers[] = {1, 2, 4};
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(scans[i].sequence, expected_numbers[i]);
    EXPECT_EQ(scans[i].pixels, scan_number(expected_numbers[i]).pixels);
  }
  EXPECT_EQ(counters.bytes.load(), bytes.size());
  EXPECT_EQ(counters.accepted.load(), 3u);
  EXPECT_EQ(counters.rejected_for(FrameRejection::Garbage), 1u);
  EXPECT_EQ(counters.rejected_for(FrameRejection::BadChecksum), 1u);
  EXPECT_EQ(counters.rejected_for(FrameRejection::Truncated), 1u);
  ASSERT_EQ(reported.size(), 3u);
  const std::size_t scan_bytes = encode_scan(scan_number(1)).size();
  EXPECT_EQ(reported[0].message,
            fmt::format("usb 1234:abcd: stream byte {}: 5 bytes that are not a frame (no "
                        "\"ESLC\" magic)",
                        scan_bytes));
  EXPECT_THAT(reported[1].message, StartsWith("usb 1234:abcd: stream byte"));
  EXPECT_THAT(reported[1].message, HasSubstr("body CRC-32"));
  EXPECT_THAT(reported[2].message, HasSubstr("the stream ended 1000 bytes into a frame"));

  // Plugged in again: a fresh stream, its bytes counted from 0.
  feed_in_packets(stream, {'x'}, 512);
  feed_in_packets(stream, encode_scan(scan_number(6)), 1024);  // SuperSpeed packets
  const std::vector<Scan> later = queue.take_all();
  ASSERT_EQ(later.size(), 1u);
  EXPECT_EQ(later[0].sequence, 6u);
  ASSERT_EQ(reported.size(), 4u);
  EXPECT_THAT(reported[3].message, StartsWith("usb 1234:abcd: stream byte 0: 1 bytes"));
}

TEST(UsbScanSource, AnAbsentDeviceIsWaitedForAndNothingCountedAndItStopsPromptly) {
  ScanQueue queue(4);
  UsbSourceOptions options;
  options.device = parse_usb_device_id("1234:abcd").value();
  options.poll_interval_s = 0.05;  // several looks during the test where there is no hotplug
  UsbScanSource source(options, queue);
  EXPECT_EQ(source.description(),
            "usb 1234:abcd interface 0 endpoint 0x81 (waiting for device 1234:abcd)");
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const UsbStatus status = source.status();
  EXPECT_EQ(status.state, UsbState::WaitingForDevice) << status.message;
  EXPECT_EQ(status.message, "waiting for device 1234:abcd");
  EXPECT_STREQ(to_string(status.state), "waiting_for_device");
  EXPECT_EQ(source.counters().connections.load(), 0u);
  EXPECT_EQ(source.counters().bytes.load(), 0u);
  EXPECT_EQ(source.counters().accepted.load(), 0u);
  EXPECT_EQ(source.counters().rejected_total(), 0u);
  const auto start = std::chrono::steady_clock::now();
  source.stop();
  // The event loop is interrupted, not waited out (its own wait is at most 100 ms).
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::milliseconds(500));
  source.stop();  // idempotent
}

TEST(UsbScanSource, ASerialNarrowsTheDeviceAndBadOptionsAreRefused) {
  ScanQueue queue(4);
  UsbSourceOptions options;
  options.device = {0x1234, 0xabcd};
  options.serial = "SN042";
  options.endpoint = 0x82;
  options.interface_number = 1;
  {
    UsbScanSource source(options, queue);
    EXPECT_EQ(source.status().message, "waiting for device 1234:abcd serial SN042");
    EXPECT_EQ(source.description(),
              "usb 1234:abcd serial SN042 interface 1 endpoint 0x82 "
              "(waiting for device 1234:abcd serial SN042)");
  }
  UsbSourceOptions out = options;
  out.endpoint = 0x01;
  try {
    UsbScanSource source(out, queue);
    FAIL() << "took an OUT endpoint";
  } catch (const std::invalid_argument& error) {
    EXPECT_THAT(error.what(), HasSubstr("ingest.usb_endpoint 0x01 is an OUT endpoint"));
  }
  UsbSourceOptions odd = options;
  odd.transfer_bytes = 1000;
  EXPECT_THROW(UsbScanSource(odd, queue), std::invalid_argument);
}

}  // namespace
}  // namespace echoslice::io
