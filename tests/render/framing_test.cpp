// The default camera: the content projected through the camera's own matrices (camera.hpp,
// which tests/render/camera_test checks against glm) fills kFramingFill of the view along
// the limiting axis and is centred along both; the view direction follows the data.

#include "echoslice/render/core/framing.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <gtest/gtest.h>
#include <glm/geometric.hpp>

namespace echoslice::render {
namespace {

struct Extent {
  double x_min = std::numeric_limits<double>::infinity(), x_max = -x_min;
  double y_min = x_min, y_max = -x_min;
};

// Normalised device coordinates of the points under the camera.
Extent projected(const std::vector<glm::dvec3>& points, const Camera& camera, double aspect) {
  const glm::dmat4 clip = projection_matrix(camera, aspect, 1e-3, 1e6) * view_matrix(camera);
  Extent e;
  for (const glm::dvec3& p : points) {
    const glm::dvec4 c = clip * glm::dvec4(p, 1.0);
    EXPECT_GT(c.w, 0.0) << "a point behind the eye";
    e.x_min = std::min(e.x_min, c.x / c.w);
    e.x_max = std::max(e.x_max, c.x / c.w);
    e.y_min = std::min(e.y_min, c.y / c.w);
    e.y_max = std::max(e.y_max, c.y / c.w);
  }
  return e;
}

std::vector<glm::dvec3> box_corners(const glm::dvec3& lo, const glm::dvec3& hi) {
  std::vector<glm::dvec3> corners;
  for (int i = 0; i < 8; ++i) {
    corners.push_back({i & 1 ? hi.x : lo.x, i & 2 ? hi.y : lo.y, i & 4 ? hi.z : lo.z});
  }
  return corners;
}

TEST(FitCamera, FillsTheLimitingAxisAndCentresBoth) {
  const std::vector<glm::dvec3> points = box_corners({100, -20, -30}, {400, 20, 0});
  for (const double aspect : {768.0 / 407.0, 0.5}) {
    ViewAxes axes;
    axes.forward = glm::normalize(glm::dvec3(0.3, 1.0, -0.4));
    axes.up =
        glm::normalize(glm::cross(glm::cross(axes.forward, glm::dvec3(0, 0, 1)), axes.forward));
    const Camera camera = fit_camera(points, axes, aspect);
    const Extent e = projected(points, camera, aspect);
    // Exact up to rounding: the fit is closed-form.
    const double fill = std::max(e.x_max - e.x_min, e.y_max - e.y_min) / 2.0;
    EXPECT_NEAR(fill, kFramingFill, 1e-9) << "aspect " << aspect;
    EXPECT_LE(std::max({e.x_max, -e.x_min, e.y_max, -e.y_min}), kFramingFill + 1e-9);
    EXPECT_NEAR(e.x_max + e.x_min, 0.0, 1e-9);
    EXPECT_NEAR(e.y_max + e.y_min, 0.0, 1e-9);
  }
}

FramingContent sweep(io::Modality modality, std::uint32_t scans) {
  FramingContent content;
  content.modality = modality;
  content.scans = scans;
  content.points = box_corners({0, 0, -30}, {200, 60, 0});
  content.track = {200, 0, 0};  // along +x
  content.beam = {0, 0, -1};    // downwards
  content.normal = {1, 0, 0};   // the planes face along the track
  return content;
}

TEST(FramingAxes, SonarSeesTheTrackFromTheSideRunningLeftToRight) {
  const FramingContent content = sweep(io::Modality::Sonar, 200);
  const ViewAxes axes = framing_axes(content);
  const glm::dvec3 right = glm::cross(axes.forward, axes.up);
  EXPECT_GT(glm::dot(right, glm::normalize(content.track)), 0.99);
  EXPECT_LT(axes.forward.z, 0.0);  // from above
  EXPECT_NEAR(std::asin(-axes.forward.z) * 180.0 / 3.14159265358979, 25.0, 1e-9);
  EXPECT_GT(axes.up.z, 0.8);
}

TEST(FramingAxes, AFewScansAreSeenFaceOn) {
  const ViewAxes axes = framing_axes(sweep(io::Modality::Sonar, 5));
  EXPECT_NEAR(axes.forward.x, 1.0, 1e-12);  // along the normal, the way the track goes
  EXPECT_NEAR(axes.up.z, 1.0, 1e-12);
  // Ultrasound: up is towards the probe (against the beam).
  FramingContent probe = sweep(io::Modality::Ultrasound, 5);
  probe.beam = {0, -1, 0};
  probe.normal = {0, 0, 1};
  probe.track = {0, 0, 0.01};
  const ViewAxes face = framing_axes(probe);
  EXPECT_NEAR(face.forward.z, 1.0, 1e-12);
  EXPECT_NEAR(face.up.y, 1.0, 1e-12);
}

TEST(FramingAxes, UltrasoundLooksAlongTheBeamItsLongestExtentAcross) {
  FramingContent probe = sweep(io::Modality::Ultrasound, 100);
  const ViewAxes axes = framing_axes(probe);
  // 20° off the beam; the track (the longest extent, x) across the view.
  EXPECT_NEAR(glm::dot(axes.forward, probe.beam), std::cos(20.0 * 3.14159265358979 / 180.0), 1e-9);
  EXPECT_GT(glm::dot(glm::cross(axes.forward, axes.up), glm::dvec3(1, 0, 0)), 0.99);
}

TEST(FramedCamera, EmptyContentKeepsTheOldDefault) {
  const Camera framed = framed_camera(FramingContent{}, 2.0);
  const Camera old = default_camera(io::Aabb{}, 2.0);
  EXPECT_EQ(framed.eye, old.eye);
  EXPECT_EQ(framed.target, old.target);
}

}  // namespace
}  // namespace echoslice::render
