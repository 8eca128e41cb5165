// Pairing with scan skipping (Paper D, Fig. 4): time order across the cyclic store, the
// parity layer at the wrap, the chain closed on the newest scan, breaks at geometry changes.

#include "echoslice/reconstruction/scan_pairing.hpp"

#include <gtest/gtest.h>

#include "reference/scan_factory.hpp"

namespace echoslice::reconstruction {
namespace {

struct Expected {
  std::uint32_t older_layer, newer_layer, older_r, newer_r;
};

void expect_pairs(const std::vector<ScanPair>& pairs, const std::vector<Expected>& expected) {
  ASSERT_EQ(pairs.size(), expected.size());
  for (std::size_t i = 0; i < pairs.size(); ++i) {
    EXPECT_EQ(pairs[i].older_layer, expected[i].older_layer) << "pair " << i;
    EXPECT_EQ(pairs[i].newer_layer, expected[i].newer_layer) << "pair " << i;
    EXPECT_EQ(pairs[i].older_r, expected[i].older_r) << "pair " << i;
    EXPECT_EQ(pairs[i].newer_r, expected[i].newer_r) << "pair " << i;
  }
}

ScanStore store_with(std::uint32_t capacity, int scans) {
  ScanStore store(capacity);
  for (int i = 0; i < scans; ++i) {
    io::Scan scan = testing::make_scan();
    scan.timestamp_s = 1.0 + i;
    store.insert(scan);
  }
  return store;
}

TEST(ScanPairing, Fig4aWithoutSkippingUsesTheParityLayerAtTheWrap) {
  // 10 layers, 13 scans: E = 3; time order runs through layers 3..9, then 0..2.
  const ScanStore store = store_with(10, 13);
  ASSERT_EQ(store.entry_position(), 3u);
  expect_pairs(pair_scans(store, 1), {{3, 4, 3, 4},
                                      {4, 5, 4, 5},
                                      {5, 6, 5, 6},
                                      {6, 7, 6, 7},
                                      {7, 8, 7, 8},
                                      {8, 9, 8, 9},
                                      {9, 0, 9, 10},  // parity
                                      {0, 1, 0, 1},
                                      {1, 2, 1, 2}});
}

TEST(ScanPairing, Fig4bSkippingClosesTheChainOnTheNewestScan) {
  // The store has not wrapped: layers 0..6 hold 7 scans; k = 2 pairs (0,2), (2,4), (4,6).
  expect_pairs(pair_scans(store_with(12, 7), 2), {{0, 2, 0, 2}, {2, 4, 2, 4}, {4, 6, 4, 6}});
  // 8 scans: the last pair skips fewer than k to end on the newest scan.
  expect_pairs(pair_scans(store_with(12, 8), 2),
               {{0, 2, 0, 2}, {2, 4, 2, 4}, {4, 6, 4, 6}, {6, 7, 6, 7}});
  expect_pairs(pair_scans(store_with(12, 8), 3), {{0, 3, 0, 3}, {3, 6, 3, 6}, {6, 7, 6, 7}});
}

TEST(ScanPairing, SkippingNeverSpansTheWrap) {
  // 10 layers, 13 scans, k = 2: time order 3..9, 0..2. A pair may not run from layer 8 over
  // 9 into 0, so the chain stops at 9, takes (9, parity) alone, and resumes at 0.
  expect_pairs(pair_scans(store_with(10, 13), 2),
               {{3, 5, 3, 5}, {5, 7, 5, 7}, {7, 9, 7, 9}, {9, 0, 9, 10}, {0, 2, 0, 2}});
  expect_pairs(pair_scans(store_with(10, 13), 4),
               {{3, 7, 3, 7}, {7, 9, 7, 9}, {9, 0, 9, 10}, {0, 2, 0, 2}});
}

TEST(ScanPairing, SkippingBreaksWhereTheGeometryChanges) {
  ScanStore store(12);
  for (int i = 0; i < 9; ++i) {
    // The operator changes the range after scan 4: more samples per beam from scan 5 on.
    io::Scan scan = testing::make_scan(8, i < 5 ? 6 : 9);
    scan.timestamp_s = 1.0 + i;
    store.insert(scan);
  }
  // k = 3: (0,3); then 3 → 4 is fine but 4 → 5 changes size, so (3,4), (4,5) alone, (5,8).
  expect_pairs(pair_scans(store, 3), {{0, 3, 0, 3}, {3, 4, 3, 4}, {4, 5, 4, 5}, {5, 8, 5, 8}});
}

TEST(ScanPairing, TooFewScansGiveNoPairs) {
  EXPECT_TRUE(pair_scans(store_with(4, 0), 1).empty());
  EXPECT_TRUE(pair_scans(store_with(4, 1), 1).empty());
  EXPECT_EQ(pair_scans(store_with(4, 2), 5).size(), 1u);
}

TEST(ScanPairing, OnlyLiveScansArePaired) {
  ScanStore store(10, 2.5);  // time-to-live 2.5 s
  for (int i = 0; i < 6; ++i) {
    io::Scan scan = testing::make_scan();
    scan.timestamp_s = 1.0 + i;
    store.insert(scan);
  }
  expect_pairs(pair_scans(store, 1), {{3, 4, 3, 4}, {4, 5, 4, 5}});
}

}  // namespace
}  // namespace echoslice::reconstruction

namespace echoslice::reconstruction {
namespace {

// Scans 1 cm apart along y whose x position follows `offset_m(i)`.
template <class Offset>
ScanStore moving_store(int scans, Offset offset_m) {
  ScanStore store(64);
  for (int i = 0; i < scans; ++i) {
    io::Scan scan = testing::make_scan();
    scan.timestamp_s = 1.0 + i;
    scan.pose[3] = glm::dvec4(offset_m(i), 0.01 * i, 0.0, 1.0);
    store.insert(scan);
  }
  return store;
}

TEST(ScanPairingWithin, SteadyStraightTrackMergesUpToTheLargestSpan) {
  const ScanStore store = moving_store(20, [](int) { return 0.0; });
  const auto pairs = pair_scans_within(store, 1e-9, 8);
  // 19 steps in spans of at most 8, ending on the newest scan: 8 + 8 + 3.
  ASSERT_EQ(pairs.size(), 3u);
  EXPECT_EQ(pairs[0].newer_r - pairs[0].older_r, 8u);
  EXPECT_EQ(pairs[2].newer_layer, 19u);
}

TEST(ScanPairingWithin, SkippedScanOffTheLineLimitsTheSpan) {
  // Scan 5 sits 2 mm to the side; every pair spanning it errs by up to 2 mm.
  const ScanStore store = moving_store(11, [](int i) { return i == 5 ? 0.002 : 0.0; });
  std::vector<std::uint32_t> across{3, 4, 5, 6, 7};
  EXPECT_NEAR(skipping_error_m(store, across), 0.002, 1e-12);
  for (const ScanPair& pair : pair_scans_within(store, 0.001, 32)) {
    const bool spans_5 = pair.older_r < 5 && pair.newer_r > 5;
    EXPECT_FALSE(spans_5) << pair.older_r << "–" << pair.newer_r;
  }
  // With a looser tolerance one pair covers everything.
  EXPECT_EQ(pair_scans_within(store, 0.0025, 32).size(), 1u);
}

TEST(ScanPairingWithin, AcceleratingTrackErrsByTheDeviationFromLinear) {
  // x = 0.001 i²: over scans 0..4, scan 2 is at 0.004 against the interpolated 0.008.
  const ScanStore store = moving_store(5, [](int i) { return 0.001 * i * i; });
  EXPECT_NEAR(skipping_error_m(store, {0, 1, 2, 3, 4}), 0.004, 1e-12);
  EXPECT_EQ(skipping_error_m(store, {0, 1}), 0.0);
}

}  // namespace
}  // namespace echoslice::reconstruction
