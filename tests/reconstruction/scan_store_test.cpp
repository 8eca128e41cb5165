// Scan store bookkeeping (Paper D, D.4.2): cyclic overwrite, entry position E, the parity
// layer, per-layer extent, time-to-live, capacity changes keeping the newest scans.

#include "echoslice/reconstruction/scan_store.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "reference/scan_factory.hpp"

namespace echoslice::reconstruction {
namespace {

using ::testing::ElementsAre;

io::Scan scan_at(double timestamp_s, std::uint32_t width = 8, std::uint32_t height = 6) {
  io::Scan scan = testing::make_scan(width, height);
  scan.timestamp_s = timestamp_s;
  scan.sequence = static_cast<std::uint64_t>(timestamp_s * 10);
  return scan;
}

TEST(ScanStore, FillsLayersInOrderThenOverwritesTheOldest) {
  ScanStore store(4);
  EXPECT_EQ(store.layer_count(), 5u);  // n + 1: the parity layer
  std::vector<LayerUpload> uploads;
  for (int i = 0; i < 6; ++i) uploads.push_back(store.insert(scan_at(1.0 + i)));
  // Layers 0, 1, 2, 3, then the oldest (0) and next oldest (1) are overwritten.
  EXPECT_EQ(uploads[0].layer, 0u);
  EXPECT_TRUE(uploads[0].also_parity_layer);  // layer 0 costs two uploads
  EXPECT_EQ(uploads[3].layer, 3u);
  EXPECT_FALSE(uploads[3].also_parity_layer);
  EXPECT_EQ(uploads[4].layer, 0u);
  EXPECT_TRUE(uploads[4].also_parity_layer);
  EXPECT_EQ(uploads[5].layer, 1u);
  EXPECT_EQ(store.size(), 4u);
  EXPECT_EQ(store.entry_position(), 2u);  // the oldest kept scan (t = 3) is in layer 2
  EXPECT_EQ(store.layer(2).timestamp_s, 3.0);
  EXPECT_EQ(store.newest().timestamp_s, 6.0);
  EXPECT_THAT(store.live_layers(), ElementsAre(2u, 3u, 0u, 1u));
}

// A looping replay's next lap (io::Scan::starts_survey) begins an empty store at layer 0:
// the laps' scans over the same ground are never rendered together.
TEST(ScanStore, AScanThatStartsASurveyEmptiesTheStore) {
  ScanStore store(4);
  for (int i = 0; i < 6; ++i) (void)store.insert(scan_at(1.0 + i));
  const std::uint64_t before = store.generation();
  io::Scan lap = scan_at(10.0);
  lap.starts_survey = true;
  const LayerUpload upload = store.insert(lap);
  EXPECT_EQ(upload.layer, 0u);
  EXPECT_TRUE(upload.also_parity_layer);
  EXPECT_EQ(store.size(), 1u);
  EXPECT_EQ(store.entry_position(), 0u);
  EXPECT_THAT(store.live_layers(), ElementsAre(0u));
  EXPECT_NE(store.generation(), before);
  (void)store.insert(scan_at(11.0));
  EXPECT_EQ(store.size(), 2u);
}

TEST(ScanStore, KeepsEachScansOwnExtentAndIntensityRange) {
  ScanStore store(3);
  store.insert(scan_at(1.0, 8, 6));
  io::Scan small = scan_at(2.0, 4, 3);
  small.valid_extent = io::PixelRect{1, 1, 2, 2};
  store.insert(small);
  EXPECT_EQ(store.layer(0).width, 8u);
  EXPECT_EQ(store.layer(1).width, 4u);
  EXPECT_EQ(store.layer(1).height, 3u);
  EXPECT_EQ(store.layer(1).valid, (io::PixelRect{1, 1, 2, 2}));
  // make_scan's u8 value of pixel index i is (37 i + 11) mod 256; the valid pixels of the
  // 4 × 3 scan are indices 5, 6, 9, 10: values 196, 233, 88 (= 344 mod 256), 125.
  EXPECT_FLOAT_EQ(store.layer(1).min_intensity, 88.0f / 255.0f);
  EXPECT_FLOAT_EQ(store.layer(1).max_intensity, 233.0f / 255.0f);
}

TEST(ScanStore, TimeToLiveDropsOldScansFromTheRenderedSetBeforeTheStoreIsFull) {
  ScanStore store(10, 2.5);
  for (int i = 0; i < 6; ++i) store.insert(scan_at(1.0 + i));
  // Newest at t = 6: scans at t ≥ 3.5 are alive.
  EXPECT_THAT(store.live_layers(), ElementsAre(3u, 4u, 5u));
  const auto before = store.generation();
  store.set_time_to_live(std::nullopt);
  EXPECT_NE(store.generation(), before);
  EXPECT_EQ(store.live_layers().size(), 6u);
}

TEST(ScanStore, CapacityChangeKeepsTheNewestScansCompactedInTimeOrder) {
  ScanStore store(4);
  for (int i = 0; i < 6; ++i) store.insert(scan_at(1.0 + i));  // layers 2,3,0,1 hold t = 3..6
  const auto moves = store.set_capacity(3);
  ASSERT_EQ(moves.size(), 3u);
  EXPECT_EQ(moves[0].from, 3u);  // t = 4
  EXPECT_EQ(moves[0].to, 0u);
  EXPECT_EQ(moves[1].from, 0u);  // t = 5
  EXPECT_EQ(moves[2].from, 1u);  // t = 6
  EXPECT_EQ(moves[2].to, 2u);
  EXPECT_EQ(store.entry_position(), 0u);
  EXPECT_EQ(store.size(), 3u);
  EXPECT_EQ(store.layer(0).timestamp_s, 4.0);
  EXPECT_THAT(store.live_layers(), ElementsAre(0u, 1u, 2u));
  // Growing keeps everything and leaves room.
  const auto grown = store.set_capacity(8);
  EXPECT_EQ(grown.size(), 3u);
  EXPECT_EQ(store.insert(scan_at(7.0)).layer, 3u);
}

TEST(ScanStore, GenerationChangesWithTheStoredSet) {
  ScanStore store(2);
  const auto g0 = store.generation();
  store.insert(scan_at(1.0));
  const auto g1 = store.generation();
  EXPECT_NE(g0, g1);
  EXPECT_EQ(store.generation(), g1);  // reading does not change it
  (void)store.live_layers();
  EXPECT_EQ(store.generation(), g1);
}

}  // namespace
}  // namespace echoslice::reconstruction
