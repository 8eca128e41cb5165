// The live filter stage: every scan handed on in arrival order, filtered exactly as the
// filter filters it alone; a full output holds it back (nothing dropped); it stops promptly.

#include "echoslice/filter/filter_stage.hpp"

#include <chrono>
#include <thread>

#include <gtest/gtest.h>

#include "reference/scan_factory.hpp"

namespace echoslice::filter {
namespace {

using namespace std::chrono_literals;

io::Scan speckled_scan(std::uint64_t n) {
  io::Scan scan = testing::make_scan(48, 40);
  scan.sequence = n;
  scan.timestamp_s = static_cast<double>(n);
  std::uint32_t state = 12345u + static_cast<std::uint32_t>(n);
  for (std::uint8_t& p : scan.pixels) {
    state = state * 1664525u + 1013904223u;
    p = static_cast<std::uint8_t>(state >> 24);
  }
  return scan;
}

TEST(FilterStage, HandsEveryScanOnInOrderFilteredAsTheFilterAloneDoes) {
  StreamlineFilterParams params;
  params.threads = 2;
  io::ScanQueue output(2);  // smaller than the stream: the stage waits, nothing is lost
  FilterStage stage(params, output);
  std::thread source([&] {
    for (std::uint64_t n = 0; n < 12; ++n) ASSERT_TRUE(stage.input().push(speckled_scan(n)));
  });
  std::vector<io::Scan> out;
  const auto deadline = std::chrono::steady_clock::now() + 20s;
  while (out.size() < 12 && std::chrono::steady_clock::now() < deadline) {
    for (io::Scan& s : output.take_all(20ms)) out.push_back(std::move(s));
  }
  source.join();
  ASSERT_EQ(out.size(), 12u);
  const StreamlineFilter alone(params);
  for (std::uint64_t n = 0; n < 12; ++n) {
    EXPECT_EQ(out[n].sequence, n);
    const io::Scan expected = alone.apply(speckled_scan(n));
    EXPECT_EQ(out[n].pixels, expected.pixels) << "scan " << n;
    EXPECT_NE(out[n].pixels, speckled_scan(n).pixels);  // it did filter
  }
  EXPECT_EQ(stage.filtered(), 12u);
  EXPECT_GT(stage.mean_filter_ms(), 0.0);
}

TEST(FilterStage, StopsPromptlyWhenTheOutputCloses) {
  io::ScanQueue output(1);
  auto stage = std::make_unique<FilterStage>(StreamlineFilterParams{}, output);
  for (std::uint64_t n = 0; n < 3; ++n) ASSERT_TRUE(stage->input().push(speckled_scan(n)));
  std::this_thread::sleep_for(100ms);  // one scan in the output, the stage blocked on the next
  output.close();
  const auto begin = std::chrono::steady_clock::now();
  stage.reset();
  EXPECT_LT(std::chrono::steady_clock::now() - begin, 1s);
}

}  // namespace
}  // namespace echoslice::filter
