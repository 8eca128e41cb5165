// Survey directory write → read: bit-exact pixels in every pixel and bitmap format, poses
// and timestamps to 1e-12, geometry inherited from survey.toml or given per scan.

#include <cmath>
#include <tuple>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "echoslice/io/survey/survey_reader.hpp"
#include "echoslice/io/survey/survey_writer.hpp"
#include "fixtures/temp_dir.hpp"
#include "reference/scan_factory.hpp"

namespace echoslice::io {
namespace {

using echoslice::testing::make_scan;
using echoslice::testing::read_file;
using echoslice::testing::TempDir;
using ::testing::HasSubstr;
using ::testing::Not;

// A rigid pose with awkward doubles (full mantissas), varying per scan.
glm::dmat4 awkward_pose(int i) {
  const double a = 0.1234567890123 + i * 0.7;
  const double b = -0.9876543210987 + i * 0.31;
  const glm::dvec3 x(std::cos(a), std::sin(a), 0.0);
  const glm::dvec3 y(-std::sin(a) * std::cos(b), std::cos(a) * std::cos(b), std::sin(b));
  const glm::dvec3 z = glm::cross(x, y);
  glm::dmat4 m(1.0);
  m[0] = glm::dvec4(x, 0);
  m[1] = glm::dvec4(y, 0);
  m[2] = glm::dvec4(z, 0);
  m[3] = glm::dvec4(1234.5678901234567 * (i + 1), -0.000123456789 * i, -98.76543210987, 1);
  return m;
}

SurveyManifest fan_manifest() {
  SurveyManifest manifest;
  manifest.name = "round trip";
  FanGeometry fan;
  fan.angle_start_deg = -70.0;
  fan.angle_stop_deg = 70.0;
  fan.range_start_m = 0.5;
  fan.range_stop_m = 100.0;
  manifest.default_geometry = fan;
  return manifest;
}

class SurveyRoundTrip : public ::testing::TestWithParam<std::tuple<PixelFormat, BitmapFormat>> {};

TEST_P(SurveyRoundTrip, PixelsBitExactPosesAndTimestampsTo1e12) {
  const auto [pixel_format, bitmap_format] = GetParam();
  TempDir dir;
  const SurveyManifest manifest = fan_manifest();
  SurveyWriterOptions options;
  options.bitmap_format = bitmap_format;
  auto writer = SurveyWriter::create(dir / "survey", manifest, options);
  ASSERT_TRUE(writer.ok()) << writer.error().message;

  std::vector<Scan> written;
  for (int i = 0; i < 3; ++i) {
    Scan scan = make_scan(45 - i, 20 + i, pixel_format);  // sizes change within the stream
    scan.sequence = 1000 + 3 * static_cast<std::uint64_t>(i);
    scan.timestamp_s = 1270000123.25 + i * 0.6666666666666666;
    scan.pose = awkward_pose(i);
    scan.geometry = *manifest.default_geometry;
    if (i == 1) scan.geometry = CartesianGeometry{{0.25e-3, 0.3e-3}, {-5.625e-3, 1e-3}};
    if (i == 2) scan.valid_extent = PixelRect{1, 2, 40, 18};
    ASSERT_TRUE(writer->write(scan).ok());
    written.push_back(std::move(scan));
  }

  auto loaded = load_survey(dir / "survey");
  ASSERT_TRUE(loaded.ok()) << loaded.error().message;
  EXPECT_EQ(loaded->skipped, 0u);
  EXPECT_THAT(loaded->problems, ::testing::IsEmpty());
  EXPECT_EQ(loaded->manifest.name, "round trip");
  ASSERT_EQ(loaded->scans.size(), written.size());
  for (std::size_t i = 0; i < written.size(); ++i) {
    const Scan& a = written[i];
    const Scan& b = loaded->scans[i];
    EXPECT_EQ(b.sequence, a.sequence);
    EXPECT_NEAR(b.timestamp_s, a.timestamp_s, 1e-12 * std::abs(a.timestamp_s));
    for (int k = 0; k < 16; ++k) {
      EXPECT_NEAR(pose_element(b.pose, k), pose_element(a.pose, k), 1e-12) << "pose[" << k << "]";
    }
    EXPECT_EQ(b.width, a.width);
    EXPECT_EQ(b.height, a.height);
    EXPECT_EQ(b.pixel_format, a.pixel_format);
    EXPECT_TRUE(b.pixels == a.pixels) << "pixels differ in scan " << i;
    EXPECT_TRUE(b.geometry == a.geometry) << "geometry differs in scan " << i;
    EXPECT_EQ(b.valid_extent, a.valid_extent);
  }
}

INSTANTIATE_TEST_SUITE_P(AllPixelAndBitmapFormats, SurveyRoundTrip,
                         ::testing::Values(std::tuple{PixelFormat::U8, BitmapFormat::Png},
                                           std::tuple{PixelFormat::U8, BitmapFormat::Tiff},
                                           std::tuple{PixelFormat::U16, BitmapFormat::Png},
                                           std::tuple{PixelFormat::U16, BitmapFormat::Tiff},
                                           std::tuple{PixelFormat::F32, BitmapFormat::Exr},
                                           std::tuple{PixelFormat::F32, BitmapFormat::Tiff}),
                         [](const auto& test_info) {
                           return std::string(to_string(std::get<0>(test_info.param))) +
                                  (std::get<1>(test_info.param) == BitmapFormat::Png    ? "Png"
                                   : std::get<1>(test_info.param) == BitmapFormat::Tiff ? "Tiff"
                                                                                        : "Exr");
                         });

TEST(SurveyWriter, HeaderOmitsGeometryInheritedFromTheManifest) {
  TempDir dir;
  const SurveyManifest manifest = fan_manifest();
  auto writer = SurveyWriter::create(dir / "s", manifest);
  ASSERT_TRUE(writer.ok());
  Scan inherited = make_scan(45, 10);
  inherited.geometry = *manifest.default_geometry;
  Scan own = make_scan(45, 10);
  own.timestamp_s += 1.0;
  ASSERT_TRUE(writer->write(inherited).ok());
  ASSERT_TRUE(writer->write(own).ok());
  EXPECT_THAT(read_file(dir / "s/scans/000000.toml"), Not(HasSubstr("[geometry]")));
  EXPECT_THAT(read_file(dir / "s/scans/000001.toml"), HasSubstr("type = \"cartesian\""));
  EXPECT_THAT(read_file(dir / "s/survey.toml"), HasSubstr("type = \"fan\""));
}

TEST(SurveyWriter, PerBeamAngleListRoundTrips) {
  TempDir dir;
  SurveyManifest manifest;
  manifest.name = "listed beams";
  auto writer = SurveyWriter::create(dir / "s", manifest);
  ASSERT_TRUE(writer.ok());
  Scan scan = make_scan(4, 10);
  FanGeometry fan;
  fan.beam_angles_deg = {-44.9, -10.123456789, 3.0, 60.5};
  const auto edges = fan_edge_angles_deg(fan);  // a read geometry carries the outer edges
  fan.angle_start_deg = edges[0];
  fan.angle_stop_deg = edges[1];
  fan.range_start_m = 2.0;
  fan.range_stop_m = 50.0;
  scan.geometry = fan;
  ASSERT_TRUE(writer->write(scan).ok());
  auto loaded = load_survey(dir / "s");
  ASSERT_TRUE(loaded.ok());
  ASSERT_EQ(loaded->scans.size(), 1u);
  EXPECT_TRUE(loaded->scans[0].geometry == scan.geometry);
}

TEST(SurveyWriter, RefusesNonEmptyDirectoryUnlessOverwriting) {
  TempDir dir;
  echoslice::testing::write_file(dir / "keep.txt", "user data");
  auto refused = SurveyWriter::create(dir.path(), fan_manifest());
  ASSERT_FALSE(refused.ok());
  EXPECT_THAT(refused.error().message, HasSubstr("exists and is not empty"));
  SurveyWriterOptions options;
  options.overwrite = true;
  EXPECT_TRUE(SurveyWriter::create(dir.path(), fan_manifest(), options).ok());
  EXPECT_EQ(read_file(dir / "keep.txt"), "user data");  // only survey files are replaced
}

TEST(SurveyWriter, RefusesInvalidScansAndF32InPng) {
  TempDir dir;
  SurveyWriterOptions options;
  options.bitmap_format = BitmapFormat::Png;
  auto writer = SurveyWriter::create(dir / "s", fan_manifest(), options);
  ASSERT_TRUE(writer.ok());
  Scan bad = make_scan();
  bad.timestamp_s = std::nan("");
  const Status invalid = writer->write(bad);
  ASSERT_FALSE(invalid.ok());
  EXPECT_THAT(invalid.error().message, HasSubstr("timestamp is nan"));
  const Status png = writer->write(make_scan(8, 6, PixelFormat::F32));
  ASSERT_FALSE(png.ok());
  EXPECT_THAT(png.error().message, HasSubstr("PNG cannot hold f32 pixels"));
  EXPECT_EQ(writer->written(), 0u);
}

}  // namespace
}  // namespace echoslice::io
