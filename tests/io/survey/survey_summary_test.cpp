// What `echoslice info` reports, computed on scans with hand-chosen times and poses.

#include <gtest/gtest.h>

#include "echoslice/io/survey/survey_summary.hpp"
#include "reference/scan_factory.hpp"

namespace echoslice::io {
namespace {

TEST(SurveySummary, CountsSpanRateTrackAndSizes) {
  SurveySummary summary;
  for (int i = 0; i < 5; ++i) {
    Scan scan = testing::make_scan(i < 3 ? 8 : 4, 6);
    scan.sequence = 100 + static_cast<std::uint64_t>(i);
    scan.timestamp_s = 50.0 + 0.5 * i;                      // 2 scans/s
    scan.pose[3] = glm::dvec4(3.0 * i, 4.0 * i, 0.0, 1.0);  // 5 m between scans
    summary.add(scan);
  }
  EXPECT_EQ(summary.scan_count(), 5u);
  EXPECT_EQ(summary.first_sequence(), 100u);
  EXPECT_EQ(summary.last_sequence(), 104u);
  EXPECT_DOUBLE_EQ(summary.time_span_s(), 2.0);
  EXPECT_DOUBLE_EQ(summary.mean_rate_hz(), 2.0);
  EXPECT_DOUBLE_EQ(summary.track_length_m(), 20.0);
  EXPECT_DOUBLE_EQ(summary.mean_speed_m_s(), 10.0);
  ASSERT_EQ(summary.image_sizes().size(), 2u);
  EXPECT_EQ(summary.image_sizes().at({8, 6}), 3u);
  EXPECT_EQ(summary.image_sizes().at({4, 6}), 2u);
  EXPECT_EQ(summary.pixel_formats().at(PixelFormat::U8), 5u);
  // Bounds: 8 mm wide images at x = 0..12 m, y = 0..16 m.
  EXPECT_NEAR(summary.world_bounds().min.x, 0.0, 1e-12);
  EXPECT_NEAR(summary.world_bounds().max.x, 12.0 + 4e-3, 1e-12);
  EXPECT_NEAR(summary.world_bounds().max.y, 16.0 + 6e-3, 1e-12);
}

TEST(SurveySummary, EmptyAndSingleScanHaveNoRate) {
  SurveySummary summary;
  EXPECT_EQ(summary.mean_rate_hz(), 0.0);
  EXPECT_TRUE(summary.world_bounds().empty());
  summary.add(testing::make_scan());
  EXPECT_EQ(summary.mean_rate_hz(), 0.0);
  EXPECT_EQ(summary.time_span_s(), 0.0);
}

TEST(SurveySummary, DescribesGeometries) {
  FanGeometry fan;
  fan.angle_start_deg = -70;
  fan.angle_stop_deg = 70;
  fan.range_stop_m = 100;
  EXPECT_EQ(describe_geometry(fan, 45, 256),
            "fan: 45 uniform beams over -70° to 70°, range 0 to 100 m in 256 samples");
  EXPECT_EQ(describe_geometry(CartesianGeometry{{3e-4, 3e-4}, {-0.0192, 0.0}}, 128, 160),
            "cartesian: 0.3 × 0.3 mm pixels, origin (-0.0192, 0) m, image 38.4 × 48 mm");
}

}  // namespace
}  // namespace echoslice::io
