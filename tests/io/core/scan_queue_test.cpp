// The bounded hand-over to the render thread: a full queue holds its producer back; with
// superseding, a scan that the store would evict before any frame is released instead.

#include <chrono>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "echoslice/io/core/scan_queue.hpp"
#include "reference/scan_factory.hpp"

namespace echoslice::io {
namespace {

using namespace std::chrono_literals;

Scan scan_at(std::uint64_t sequence, double timestamp_s) {
  Scan scan = testing::make_scan(4, 4);
  scan.sequence = sequence;
  scan.timestamp_s = timestamp_s;
  return scan;
}

std::vector<std::uint64_t> sequences(const std::vector<Scan>& scans) {
  std::vector<std::uint64_t> out;
  for (const Scan& s : scans) out.push_back(s.sequence);
  return out;
}

TEST(ScanQueue, AFullQueueHoldsItsProducerUntilTheConsumerTakes) {
  ScanQueue queue(2);
  EXPECT_EQ(queue.try_push_for(scan_at(0, 1.0), 0ms), PushResult::Pushed);
  EXPECT_EQ(queue.try_push_for(scan_at(1, 2.0), 0ms), PushResult::Pushed);
  EXPECT_EQ(queue.try_push_for(scan_at(2, 3.0), 10ms), PushResult::Full);
  std::thread consumer([&] {
    std::this_thread::sleep_for(20ms);
    EXPECT_EQ(sequences(queue.take_all()), (std::vector<std::uint64_t>{0, 1}));
  });
  EXPECT_TRUE(queue.push(scan_at(2, 3.0)));  // blocks until the consumer took the two
  consumer.join();
  EXPECT_EQ(sequences(queue.take_all()), (std::vector<std::uint64_t>{2}));
  EXPECT_EQ(queue.take_superseded(), 0u);
}

TEST(ScanQueue, SupersedingKeepsTheNewestAStoreCanHoldAndNeverHoldsTheProducer) {
  ScanQueue queue(8);
  queue.supersede_beyond(3, [](const Scan&) { return true; });
  // Ten scans while nothing takes: the queue is never full, the oldest seven are let go.
  for (std::uint64_t n = 0; n < 10; ++n) {
    ASSERT_EQ(queue.try_push_for(scan_at(n, 1.0 + static_cast<double>(n)), 0ms), PushResult::Pushed)
        << n;
  }
  EXPECT_EQ(queue.size(), 3u);
  EXPECT_EQ(queue.take_superseded(), 7u);
  EXPECT_EQ(queue.take_superseded(), 0u);  // counted once
  EXPECT_EQ(sequences(queue.take_all()), (std::vector<std::uint64_t>{7, 8, 9}));
}

TEST(ScanQueue, ARefusedScanIsNotQueuedAndSupersedesNothing) {
  // A time order as the store keeps it: refused scans must not count as newer ones.
  ScanQueue queue(8);
  double newest = -1.0;
  std::vector<std::uint64_t> refused;
  queue.supersede_beyond(2, [&](const Scan& s) {
    if (s.timestamp_s > newest) {
      newest = s.timestamp_s;
      return true;
    }
    refused.push_back(s.sequence);
    return false;
  });
  for (auto [n, t] : std::vector<std::pair<std::uint64_t, double>>{
           {0, 1.0}, {1, 2.0}, {2, 2.0}, {3, 1.5}, {4, 3.0}}) {
    EXPECT_TRUE(queue.push(scan_at(n, t)));
  }
  EXPECT_EQ(refused, (std::vector<std::uint64_t>{2, 3}));
  EXPECT_EQ(queue.take_superseded(), 1u);  // scan 0: scans 1 and 4 are behind it
  EXPECT_EQ(sequences(queue.take_all()), (std::vector<std::uint64_t>{1, 4}));
}

TEST(ScanQueue, SupersedingNeedsAQueueAsLargeAsTheStore) {
  // keep > capacity: a full queue's oldest does not have `keep` behind it; it blocks.
  ScanQueue queue(3);
  queue.supersede_beyond(4, [](const Scan&) { return true; });
  for (std::uint64_t n = 0; n < 3; ++n) {
    ASSERT_EQ(queue.try_push_for(scan_at(n, 1.0 + static_cast<double>(n)), 0ms),
              PushResult::Pushed);
  }
  EXPECT_EQ(queue.try_push_for(scan_at(3, 4.0), 10ms), PushResult::Full);
  EXPECT_EQ(queue.take_superseded(), 0u);
  // The store shrank to 2 (a capacity command): the oldest queued scan now goes, and a full
  // queue takes the next scan by letting the one after it go.
  queue.set_superseding_keep(2);
  EXPECT_EQ(queue.take_superseded(), 1u);
  EXPECT_EQ(queue.try_push_for(scan_at(3, 4.0), 0ms), PushResult::Pushed);
  EXPECT_EQ(queue.take_superseded(), 1u);
  EXPECT_EQ(sequences(queue.take_all()), (std::vector<std::uint64_t>{2, 3}));
}

TEST(ScanQueue, AClosedQueueRefusesProducersAndKeepsWhatIsQueued) {
  ScanQueue queue(4);
  queue.supersede_beyond(2, [](const Scan&) { return true; });
  EXPECT_TRUE(queue.push(scan_at(0, 1.0)));
  queue.close();
  EXPECT_FALSE(queue.push(scan_at(1, 2.0)));
  EXPECT_EQ(queue.try_push_for(scan_at(1, 2.0), 0ms), PushResult::Closed);
  EXPECT_EQ(sequences(queue.take_all()), (std::vector<std::uint64_t>{0}));
}

}  // namespace
}  // namespace echoslice::io
