// UDP reassembly apart from the socket (issue 20): what one sender, or many, can make it hold
// is bounded in bytes and in time. Fragments are written field by field from docs/protocol.md
// (the fragment table), not by fragment_frame; time is a clock the test moves.

#include <chrono>
#include <cstring>
#include <numeric>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "echoslice/io/wire/udp_reassembly.hpp"
#include "reference/reference_wire_encoder.hpp"

namespace echoslice::io {
namespace {

using ::testing::HasSubstr;
using Clock = UdpReassembly::Clock;
using namespace std::chrono_literals;

// A fragment as docs/protocol.md's UDP table lays it out (the test's own encoder).
std::vector<std::uint8_t> datagram(std::uint32_t scan_id, std::uint32_t index, std::uint32_t count,
                                   std::uint32_t frame_bytes, std::uint32_t offset,
                                   std::span<const std::uint8_t> slice) {
  return testing::reference_fragment(scan_id, index, count, frame_bytes, offset, slice);
}

// A frame's bytes cut into `count` slices of equal size (the last takes the rest).
std::vector<std::vector<std::uint8_t>> cut(std::uint32_t scan_id,
                                           const std::vector<std::uint8_t>& frame,
                                           std::uint32_t count) {
  std::vector<std::vector<std::uint8_t>> out;
  const auto size = static_cast<std::uint32_t>(frame.size());
  const std::uint32_t slice = size / count;
  for (std::uint32_t i = 0; i < count; ++i) {
    const std::uint32_t offset = i * slice;
    const std::uint32_t n = i + 1 == count ? size - offset : slice;
    out.push_back(datagram(scan_id, i, count, size, offset, std::span(frame).subspan(offset, n)));
  }
  return out;
}

std::vector<std::uint8_t> frame_of(std::size_t bytes, std::uint8_t seed) {
  std::vector<std::uint8_t> frame(bytes);
  std::iota(frame.begin(), frame.end(), seed);
  return frame;
}

struct Outcome {
  std::vector<std::vector<std::uint8_t>> frames;
  std::vector<Rejected> rejected;
};

void collect(std::vector<ReassemblyEvent> events, Outcome& out) {
  for (ReassemblyEvent& e : events) {
    if (auto* f = std::get_if<ReassembledFrame>(&e)) {
      out.frames.emplace_back(f->frame().begin(), f->frame().end());
    } else {
      out.rejected.push_back(std::get<Rejected>(e));
    }
  }
}

TEST(UdpReassembly, FragmentsInAnyOrderMakeTheFrameBitExact) {
  UdpReassembly r({});
  const auto frame = frame_of(1000, 3);
  auto parts = cut(7, frame, 5);
  std::swap(parts[0], parts[3]);
  Outcome out;
  const Clock::time_point t0{};
  for (const auto& d : parts) collect(r.on_datagram("a", d, t0), out);
  ASSERT_EQ(out.frames.size(), 1u);
  EXPECT_EQ(out.frames[0], frame);
  EXPECT_TRUE(out.rejected.empty());
  EXPECT_EQ(r.bytes_held(), 0u);
  EXPECT_EQ(r.scans_held(), 0u);
}

// Issue 20's flood: 1,500 datagrams `id 4242 | index i | count 60000 | frame 60016 | offset 0 |
// 60000 bytes`. Each slice claims the same bytes; today's receiver kept all 1,500 (86 MiB).
TEST(UdpReassembly, OverlappingFragmentsAreRejectedOnArrivalAndHoldNothing) {
  UdpReassembly r({});
  const std::vector<std::uint8_t> slice(60000, 0xab);
  Outcome out;
  for (std::uint32_t i = 0; i < 1500; ++i) {
    collect(r.on_datagram("flood", datagram(4242, i, 60000, 60016, 0, slice), Clock::time_point{}),
            out);
    ASSERT_LE(r.bytes_held(), r.options().max_bytes_per_sender);
  }
  EXPECT_TRUE(out.frames.empty());
  ASSERT_EQ(out.rejected.size(), 1500u);
  for (const Rejected& x : out.rejected)
    EXPECT_EQ(x.reason, FrameRejection::Malformed) << x.message;
  // The first leaves no room for the 59,999 fragments after it; the others overlap it or start
  // where their index cannot.
  EXPECT_THAT(out.rejected[0].message, HasSubstr("no room"));
  EXPECT_THAT(out.rejected[0].message, HasSubstr("udp flood: scan 4242 fragment 0"));
  EXPECT_EQ(r.bytes_held(), 0u);
}

TEST(UdpReassembly, AFragmentOverlappingOneKeptIsRejectedAndTheScanStillCompletes) {
  UdpReassembly r({});
  const auto frame = frame_of(300, 1);
  const auto parts = cut(9, frame, 3);  // slices 0…99, 100…199, 200…299
  Outcome out;
  const Clock::time_point t0{};
  collect(r.on_datagram("a", parts[0], t0), out);
  // Fragment 1 claiming bytes 50…149: overlaps fragment 0.
  collect(r.on_datagram("a", datagram(9, 1, 3, 300, 50, std::span(frame).subspan(50, 100)), t0),
          out);
  // Fragment 2 starting at 150 with fragment 1 missing: fine on its own (fragment 1 could be
  // 100…149), but it must end at the frame's end.
  collect(r.on_datagram("a", datagram(9, 2, 3, 300, 150, std::span(frame).subspan(150, 100)), t0),
          out);
  // The same index again with other bytes: not a duplicate.
  collect(r.on_datagram("a", datagram(9, 0, 3, 300, 0, std::span(frame).subspan(1, 100)), t0), out);
  ASSERT_EQ(out.rejected.size(), 3u);
  EXPECT_THAT(out.rejected[0].message, HasSubstr("overlap fragment 0"));
  EXPECT_THAT(out.rejected[1].message, HasSubstr("the frame's end"));
  EXPECT_THAT(out.rejected[2].message, HasSubstr("unlike the fragment 0 that came before"));
  // A true duplicate is ignored; the right fragments complete the scan.
  collect(r.on_datagram("a", parts[0], t0), out);
  collect(r.on_datagram("a", parts[2], t0), out);
  collect(r.on_datagram("a", parts[1], t0), out);
  EXPECT_EQ(out.rejected.size(), 3u);
  ASSERT_EQ(out.frames.size(), 1u);
  EXPECT_EQ(out.frames[0], frame);
}

TEST(UdpReassembly, ATrickleOfFragmentsDoesNotKeepAScanAlivePastTheTimeout) {
  UdpReassembly r({.timeout_s = 1.0});
  const auto parts = cut(5, frame_of(2000, 0), 20);
  Outcome out;
  const Clock::time_point t0{};
  // One fragment every 0.1 s: each came well within the timeout of the one before.
  for (int i = 0; i < 10; ++i) {
    collect(r.on_datagram("a", parts[static_cast<std::size_t>(i)], t0 + i * 100ms), out);
    collect(r.expire(t0 + i * 100ms), out);
  }
  EXPECT_EQ(r.scans_held(), 1u);
  collect(r.expire(t0 + 999ms), out);
  EXPECT_TRUE(out.rejected.empty());
  collect(r.expire(t0 + 1000ms), out);
  ASSERT_EQ(out.rejected.size(), 1u);
  EXPECT_EQ(out.rejected[0].reason, FrameRejection::FragmentLost);
  EXPECT_THAT(out.rejected[0].message,
              HasSubstr("10 of 20 fragments (1000 of 2000 bytes) arrived; not complete 1 s after "
                        "its first fragment"));
  EXPECT_EQ(r.bytes_held(), 0u);
  EXPECT_EQ(r.scans_held(), 0u);
}

TEST(UdpReassembly, EachScanIsChargedItsFrameAndItsFragmentsOnTheFirstOne) {
  UdpReassembly r({});
  const auto parts = cut(1, frame_of(5000, 0), 10);
  Outcome out;
  collect(r.on_datagram("a", parts[0], Clock::time_point{}), out);
  EXPECT_TRUE(out.rejected.empty());
  EXPECT_EQ(r.bytes_held(), 5000u + 10u * kReassemblyBytesPerFragment);
  EXPECT_EQ(r.scans_held(), 1u);
}

TEST(UdpReassembly, OneSendersBoundDropsItsOldestScansAndRefusesAFrameThatCanNeverFit) {
  const std::uint64_t per_scan = 10000 + 2 * kReassemblyBytesPerFragment;
  UdpReassembly r({.max_scans_per_sender = 100, .max_bytes_per_sender = 3 * per_scan});
  Outcome out;
  const Clock::time_point t0{};
  for (std::uint32_t id = 1; id <= 5; ++id) {
    collect(r.on_datagram("a", cut(id, frame_of(10000, 0), 2)[0], t0), out);
    EXPECT_LE(r.bytes_held(), 3 * per_scan);
  }
  EXPECT_EQ(r.scans_held(), 3u);
  ASSERT_EQ(out.rejected.size(), 2u);
  EXPECT_THAT(out.rejected[0].message, HasSubstr("scan 1: 1 of 2 fragments"));
  EXPECT_THAT(out.rejected[0].message, HasSubstr("source.max_reassembly_bytes_per_sender"));
  EXPECT_EQ(out.rejected[0].reason, FrameRejection::FragmentLost);
  // Another sender has a bound of its own.
  collect(r.on_datagram("b", cut(1, frame_of(10000, 0), 2)[0], t0), out);
  EXPECT_EQ(r.scans_held(), 4u);
  EXPECT_EQ(out.rejected.size(), 2u);
  // A frame larger than the bound is refused before anything is kept, the scans open kept.
  const auto big = frame_of(40000, 0);
  collect(r.on_datagram("a", cut(9, big, 4)[0], t0), out);
  ASSERT_EQ(out.rejected.size(), 3u);
  EXPECT_EQ(out.rejected[2].reason, FrameRejection::Oversized);
  EXPECT_THAT(out.rejected[2].message, HasSubstr("over the bound of"));
  EXPECT_EQ(r.scans_held(), 4u);
}

TEST(UdpReassembly, TheTotalBoundDropsTheOldestScanOfAnySender) {
  const std::uint64_t per_scan = 10000 + 2 * kReassemblyBytesPerFragment;
  UdpReassembly r({.max_bytes_per_sender = 10 * per_scan, .max_bytes = 2 * per_scan});
  Outcome out;
  const Clock::time_point t0{};
  collect(r.on_datagram("a", cut(1, frame_of(10000, 0), 2)[0], t0), out);
  collect(r.on_datagram("b", cut(1, frame_of(10000, 0), 2)[0], t0), out);
  collect(r.on_datagram("c", cut(1, frame_of(10000, 0), 2)[0], t0), out);
  EXPECT_EQ(r.bytes_held(), 2 * per_scan);
  ASSERT_EQ(out.rejected.size(), 1u);
  EXPECT_THAT(out.rejected[0].message, HasSubstr("udp a: scan 1"));
  EXPECT_THAT(out.rejected[0].message, HasSubstr("source.max_reassembly_bytes)"));
}

TEST(UdpReassembly, OptionsOutOfRangeAreRefusedNamingTheKey) {
  EXPECT_THROW(
      {
        try {
          UdpReassembly r({.timeout_s = 0.0});
        } catch (const std::invalid_argument& e) {
          EXPECT_THAT(e.what(), HasSubstr("source.reassembly_timeout_s"));
          throw;
        }
      },
      std::invalid_argument);
  EXPECT_THROW(UdpReassembly({.max_scans_per_sender = 0}), std::invalid_argument);
  EXPECT_THROW(UdpReassembly({.max_bytes = 0}), std::invalid_argument);
}

}  // namespace
}  // namespace echoslice::io
