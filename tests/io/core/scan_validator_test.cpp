// Every validation problem, each by its code and its message (field and value named).

#include <cmath>
#include <cstring>
#include <limits>
#include <numbers>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "echoslice/io/core/scan_validator.hpp"
#include "reference/scan_factory.hpp"

namespace echoslice::io {
namespace {

using echoslice::testing::make_scan;
using ::testing::HasSubstr;

// The single problem of `scan`, asserting there is exactly one.
ScanProblem only_problem(const Scan& scan, const ValidationLimits& limits = {}) {
  const auto problems = validate_scan(scan, limits);
  if (problems.size() != 1) {
    std::string all;
    for (const auto& p : problems) all += "\n  " + p.message;
    ADD_FAILURE() << "expected exactly one problem, got " << problems.size() << ":" << all;
    return ScanProblem{ScanProblemCode::NonFiniteTimestamp, "", ""};
  }
  return problems.front();
}

FanGeometry me70_fan() {
  FanGeometry fan;
  fan.angle_start_deg = -70.0;
  fan.angle_stop_deg = 70.0;
  fan.range_start_m = 0.0;
  fan.range_stop_m = 100.0;
  return fan;
}

TEST(ScanValidator, AcceptsValidScansOfEveryPixelFormatAndGeometry) {
  for (PixelFormat format : {PixelFormat::U8, PixelFormat::U16, PixelFormat::F32}) {
    Scan scan = make_scan(8, 6, format);
    EXPECT_TRUE(validate_scan(scan).empty()) << to_string(format);
    scan.geometry = me70_fan();
    EXPECT_TRUE(validate_scan(scan).empty()) << to_string(format);
  }
}

TEST(ScanValidator, AcceptsRigidPoseWithRotationAndTranslation) {
  Scan scan = make_scan();
  const double a = 0.3;
  // Rotation about z by 0.3 rad, then translation (10, −20, −5).
  scan.pose = glm::dmat4(std::cos(a), std::sin(a), 0, 0, -std::sin(a), std::cos(a), 0, 0, 0, 0, 1,
                         0, 10, -20, -5, 1);
  EXPECT_TRUE(validate_scan(scan).empty());
}

TEST(ScanValidator, NonFiniteTimestamp) {
  Scan scan = make_scan();
  scan.timestamp_s = std::numeric_limits<double>::quiet_NaN();
  const ScanProblem p = only_problem(scan);
  EXPECT_EQ(p.code, ScanProblemCode::NonFiniteTimestamp);
  EXPECT_EQ(p.field, "timestamp");
  EXPECT_EQ(p.message, "timestamp is nan (must be finite seconds)");
}

TEST(ScanValidator, NonFinitePoseNamesEachElementByRowMajorIndex) {
  Scan scan = make_scan();
  set_pose_element(scan.pose, 3, std::numeric_limits<double>::quiet_NaN());
  set_pose_element(scan.pose, 6, std::numeric_limits<double>::infinity());
  const ScanProblem p = only_problem(scan);
  EXPECT_EQ(p.code, ScanProblemCode::NonFinitePose);
  EXPECT_EQ(p.message, "pose[3] is nan, pose[6] is inf (must be finite)");
  // Row-major index 3 is row 0, column 3: the x translation.
  EXPECT_TRUE(std::isnan(scan.pose[3][0]));
}

TEST(ScanValidator, PoseWithProjectiveBottomRow) {
  Scan scan = make_scan();
  set_pose_element(scan.pose, 14, 0.5);
  const ScanProblem p = only_problem(scan);
  EXPECT_EQ(p.code, ScanProblemCode::PoseNotAffine);
  EXPECT_EQ(p.message, "pose bottom row is [0, 0, 0.5, 1] (must be [0, 0, 0, 1])");
}

TEST(ScanValidator, SingularPose) {
  Scan scan = make_scan();
  scan.pose[1] = scan.pose[0];  // plane y axis equal to x axis
  const ScanProblem p = only_problem(scan);
  EXPECT_EQ(p.code, ScanProblemCode::SingularPose);
  EXPECT_THAT(p.message, HasSubstr("pose rotation part is singular (determinant 0"));
}

TEST(ScanValidator, PoseWithScaleIsNotOrthonormal) {
  Scan scan = make_scan();
  scan.pose[0][0] = 1.1;  // |RᵀR − I| = 1.21 − 1 = 0.21
  const ScanProblem p = only_problem(scan);
  EXPECT_EQ(p.code, ScanProblemCode::PoseNotOrthonormal);
  EXPECT_THAT(p.message, HasSubstr("max |RᵀR − I| = 0.21 exceeds the tolerance 0.001"));
}

TEST(ScanValidator, OrthonormalToleranceIsConfigurable) {
  Scan scan = make_scan();
  scan.pose[0][0] = 1.0002;  // 4e-4 off: within the default 1e-3, beyond 1e-4
  EXPECT_TRUE(validate_scan(scan).empty());
  ValidationLimits strict;
  strict.orthonormal_tolerance = 1e-4;
  EXPECT_EQ(only_problem(scan, strict).code, ScanProblemCode::PoseNotOrthonormal);
}

TEST(ScanValidator, ReflectionIsAcceptedAsOrthonormal) {
  // A mirrored image (x axis flipped) is still a rigid map of distances.
  Scan scan = make_scan();
  scan.pose[0][0] = -1.0;
  EXPECT_TRUE(validate_scan(scan).empty());
}

TEST(ScanValidator, ZeroDimensions) {
  Scan scan = make_scan();
  scan.width = 0;
  scan.pixels.clear();
  const ScanProblem p = only_problem(scan);
  EXPECT_EQ(p.code, ScanProblemCode::ZeroDimension);
  EXPECT_EQ(p.message, "width is 0 (must be at least 1)");

  scan = make_scan();
  scan.height = 0;
  EXPECT_EQ(only_problem(scan).message, "height is 0 (must be at least 1)");
}

TEST(ScanValidator, OversizedDimensionsAgainstDefaultAndConfiguredLimits) {
  Scan scan = make_scan(8193, 1);
  const ScanProblem p = only_problem(scan);
  EXPECT_EQ(p.code, ScanProblemCode::OversizedDimension);
  EXPECT_EQ(p.message, "width 8193 exceeds the limit 8192 (scan.max_width)");

  ValidationLimits limits;
  limits.max_height = 4;
  const ScanProblem q = only_problem(make_scan(8, 6), limits);
  EXPECT_EQ(q.message, "height 6 exceeds the limit 4 (scan.max_height)");
}

TEST(ScanValidator, PayloadSizeMismatch) {
  Scan scan = make_scan(8, 6, PixelFormat::U16);
  scan.pixels.resize(95);
  const ScanProblem p = only_problem(scan);
  EXPECT_EQ(p.code, ScanProblemCode::PayloadSizeMismatch);
  EXPECT_EQ(p.message, "pixel payload is 95 bytes but 8×6 u16 needs 96");
}

TEST(ScanValidator, UnsupportedPixelFormat) {
  Scan scan = make_scan();
  scan.pixel_format = static_cast<PixelFormat>(7);
  const ScanProblem p = only_problem(scan);
  EXPECT_EQ(p.code, ScanProblemCode::UnsupportedPixelFormat);
  EXPECT_EQ(p.message, "pixel format code 7 is not supported (u8 = 1, u16 = 2, f32 = 3)");
}

TEST(ScanValidator, NonFiniteFloatPixels) {
  Scan scan = make_scan(8, 6, PixelFormat::F32);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::memcpy(scan.pixels.data() + 4 * (2 * 8 + 5), &nan, 4);  // (u, v) = (5, 2)
  const ScanProblem p = only_problem(scan);
  EXPECT_EQ(p.code, ScanProblemCode::NonFinitePixel);
  EXPECT_THAT(p.message, HasSubstr("1 f32 values are not finite, the first at (u, v) = (5, 2)"));
}

TEST(ScanValidator, CartesianSpacingAndOrigin) {
  Scan scan = make_scan();
  scan.geometry = CartesianGeometry{{0.0, 1e-3}, {0.0, 0.0}};
  const ScanProblem p = only_problem(scan);
  EXPECT_EQ(p.code, ScanProblemCode::InvalidCartesianGeometry);
  EXPECT_EQ(p.message, "geometry.spacing[0] is 0 (must be finite and > 0 metres)");
  scan.geometry = CartesianGeometry{{1e-3, 1e-3}, {0.0, std::numeric_limits<double>::infinity()}};
  EXPECT_EQ(only_problem(scan).message, "geometry.origin[1] is inf (must be finite)");
}

TEST(ScanValidator, FanAnglesOutsideOpenInterval) {
  Scan scan = make_scan();
  FanGeometry fan = me70_fan();
  fan.angle_start_deg = -90.0;  // the interval is open: ±90° would be a beam along the plane
  scan.geometry = fan;
  const ScanProblem p = only_problem(scan);
  EXPECT_EQ(p.code, ScanProblemCode::FanAngleOutOfRange);
  EXPECT_EQ(p.field, "geometry.angle_start_deg");
  EXPECT_EQ(p.message, "geometry.angle_start_deg is -90 (must lie in (-90, 90) degrees)");

  fan = me70_fan();
  fan.angle_stop_deg = 95.5;
  scan.geometry = fan;
  EXPECT_EQ(only_problem(scan).message,
            "geometry.angle_stop_deg is 95.5 (must lie in (-90, 90) degrees)");
}

TEST(ScanValidator, FanAnglesMustIncrease) {
  Scan scan = make_scan();
  FanGeometry fan = me70_fan();
  std::swap(fan.angle_start_deg, fan.angle_stop_deg);
  scan.geometry = fan;
  const ScanProblem p = only_problem(scan);
  EXPECT_EQ(p.code, ScanProblemCode::FanAnglesNotMonotonic);
  EXPECT_THAT(p.message, HasSubstr("geometry.angle_stop_deg -70 is not greater than "
                                   "angle_start_deg 70"));
}

TEST(ScanValidator, PerBeamAngleList) {
  Scan scan = make_scan(4, 6);
  FanGeometry fan = me70_fan();
  fan.beam_angles_deg = {-30.0, -10.0, 10.0, 30.0};
  scan.geometry = fan;
  EXPECT_TRUE(validate_scan(scan).empty());

  fan.beam_angles_deg = {-30.0, -10.0, 10.0, 91.0};
  scan.geometry = fan;
  EXPECT_EQ(only_problem(scan).message,
            "geometry.beam_angles_deg[3] is 91 (must lie in (-90, 90) degrees)");

  fan.beam_angles_deg = {-30.0, 10.0, -10.0, 30.0};
  scan.geometry = fan;
  const ScanProblem p = only_problem(scan);
  EXPECT_EQ(p.code, ScanProblemCode::FanAnglesNotMonotonic);
  EXPECT_THAT(p.message, HasSubstr("geometry.beam_angles_deg[2] = -10 is not greater than [1]"));

  fan.beam_angles_deg = {-30.0, -10.0, 10.0};
  scan.geometry = fan;
  const ScanProblem q = only_problem(scan);
  EXPECT_EQ(q.code, ScanProblemCode::BeamAngleCountMismatch);
  EXPECT_EQ(q.message,
            "geometry.beam_angles_deg lists 3 beams but the image is 4 columns wide (one angle "
            "per column)");
}

TEST(ScanValidator, FanRangeStopMustExceedStart) {
  Scan scan = make_scan();
  FanGeometry fan = me70_fan();
  fan.range_start_m = 20.0;
  fan.range_stop_m = 20.0;
  scan.geometry = fan;
  const ScanProblem p = only_problem(scan);
  EXPECT_EQ(p.code, ScanProblemCode::FanRangeInvalid);
  EXPECT_EQ(p.field, "geometry.range_stop_m");
  EXPECT_THAT(p.message,
              HasSubstr("geometry.range_stop_m 20 is not greater than range_start_m 20"));

  fan.range_start_m = -1.0;
  scan.geometry = fan;
  EXPECT_EQ(only_problem(scan).message,
            "geometry.range_start_m is -1 (must be finite and ≥ 0 metres)");
}

TEST(ScanValidator, ValidExtentMustLieInsideTheImage) {
  Scan scan = make_scan(8, 6);
  scan.valid_extent = PixelRect{2, 1, 6, 5};
  EXPECT_TRUE(validate_scan(scan).empty());
  scan.valid_extent = PixelRect{3, 1, 6, 5};
  const ScanProblem p = only_problem(scan);
  EXPECT_EQ(p.code, ScanProblemCode::ValidExtentOutsideImage);
  EXPECT_EQ(p.message, "valid_extent x 3 + width 6, y 1 + height 5 exceeds the 8×6 image");
  scan.valid_extent = PixelRect{0, 0, 0, 5};
  EXPECT_EQ(only_problem(scan).message, "valid_extent is empty (0×5 pixels)");
}

TEST(ScanValidator, ReportsEveryProblemOfOneScanWithDistinctCodes) {
  Scan scan = make_scan();
  scan.timestamp_s = std::numeric_limits<double>::infinity();
  set_pose_element(scan.pose, 0, std::numeric_limits<double>::quiet_NaN());
  scan.pixels.pop_back();
  FanGeometry fan = me70_fan();
  fan.range_stop_m = -5.0;
  scan.geometry = fan;
  const auto problems = validate_scan(scan);
  ASSERT_EQ(problems.size(), 4u);
  EXPECT_EQ(problems[0].code, ScanProblemCode::NonFiniteTimestamp);
  EXPECT_EQ(problems[1].code, ScanProblemCode::NonFinitePose);
  EXPECT_EQ(problems[2].code, ScanProblemCode::PayloadSizeMismatch);
  EXPECT_EQ(problems[3].code, ScanProblemCode::FanRangeInvalid);
}

}  // namespace
}  // namespace echoslice::io
