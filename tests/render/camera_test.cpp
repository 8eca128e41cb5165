// The camera of docs/rendering.md: eye space, right = forward × up, pixel centres.

#include "echoslice/render/core/camera.hpp"

#include <cmath>

#include <gtest/gtest.h>
#include <glm/geometric.hpp>
#include <glm/vec4.hpp>

namespace echoslice::render {
namespace {

TEST(Camera, ViewMatrixPutsTheEyeAtTheOriginLookingDownMinusZ) {
  Camera camera;
  camera.eye = {10.0, 0.0, 0.0};
  camera.target = {0.0, 0.0, 0.0};
  camera.up = {0.0, 0.0, 1.0};
  const glm::dmat4 view = view_matrix(camera);
  const glm::dvec4 eye = view * glm::dvec4(camera.eye, 1.0);
  EXPECT_NEAR(glm::length(glm::dvec3(eye)), 0.0, 1e-12);
  const glm::dvec4 target = view * glm::dvec4(camera.target, 1.0);
  EXPECT_NEAR(target.z, -10.0, 1e-12);
  EXPECT_NEAR(target.x, 0.0, 1e-12);
  // forward = −x, up = +z: right = forward × up = (−1,0,0) × (0,0,1) = (0, 1, 0).
  const glm::dvec4 right = view * glm::dvec4(0.0, 1.0, 0.0, 0.0);
  EXPECT_NEAR(right.x, 1.0, 1e-12);
  const glm::dvec4 up = view * glm::dvec4(0.0, 0.0, 1.0, 0.0);
  EXPECT_NEAR(up.y, 1.0, 1e-12);
}

TEST(Camera, PerspectivePixelCentresFollowTheStatedNdc) {
  Camera camera;
  camera.eye = {0.0, 0.0, 0.0};
  camera.target = {0.0, 1.0, 0.0};
  camera.vertical_fov_deg = 90.0;
  const double aspect = 2.0;
  const glm::dmat4 m = projection_matrix(camera, aspect, 0.1, 100.0) * view_matrix(camera);
  // At distance 1 along +y, the top edge of a 90° view is z = 1, the right edge x = 2.
  const glm::dvec4 top_right = m * glm::dvec4(2.0, 1.0, 1.0, 1.0);
  EXPECT_NEAR(top_right.x / top_right.w, 1.0, 1e-12);
  EXPECT_NEAR(top_right.y / top_right.w, 1.0, 1e-12);
}

TEST(Camera, OrthographicViewHeightIsInMetres) {
  Camera camera;
  camera.eye = {0.0, -50.0, 0.0};
  camera.target = {0.0, 0.0, 0.0};
  camera.ortho_height_m = 20.0;
  const glm::dmat4 m = projection_matrix(camera, 1.5, 1.0, 100.0) * view_matrix(camera);
  const glm::dvec4 p = m * glm::dvec4(15.0, 0.0, 10.0, 1.0);  // right edge, top edge
  EXPECT_NEAR(p.x / p.w, 1.0, 1e-12);
  EXPECT_NEAR(p.y / p.w, 1.0, 1e-12);
}

TEST(Camera, DefaultCameraSeesTheWholeBox) {
  io::Aabb box;
  box.extend({-100.0, -50.0, -110.0});
  box.extend({150.0, 160.0, -5.0});
  const double aspect = 768.0 / 407.0;
  const Camera camera = default_camera(box, aspect);
  EXPECT_GT(camera.eye.z, box.max.z);  // from above
  const glm::dmat4 m = projection_matrix(camera, aspect, 1.0, 1e4) * view_matrix(camera);
  for (int c = 0; c < 8; ++c) {
    const glm::dvec3 p((c & 1) ? box.max.x : box.min.x, (c & 2) ? box.max.y : box.min.y,
                       (c & 4) ? box.max.z : box.min.z);
    const glm::dvec4 clip = m * glm::dvec4(p, 1.0);
    EXPECT_LE(std::abs(clip.x / clip.w), 1.0) << c;
    EXPECT_LE(std::abs(clip.y / clip.w), 1.0) << c;
  }
}

TEST(Camera, DefaultCameraSeesAThinSheetOfFansFromTheSide) {
  // A short recording: fans 7 m across y, 0.8 m of track along x. The view direction's
  // horizontal part must stay within 45° of the sheet's normal (x), not run along it.
  io::Aabb sheet;
  sheet.extend({0.8, -3.7, -5.1});
  sheet.extend({1.6, 3.5, -0.1});
  const Camera camera = default_camera(sheet, 768.0 / 407.0);
  const glm::dvec3 view = camera.target - camera.eye;
  const glm::dvec2 horizontal = glm::normalize(glm::dvec2(view.x, view.y));
  EXPECT_GT(std::abs(horizontal.x), std::cos(45.0 * 3.14159265358979 / 180.0));
  // A wide survey keeps the south-west view.
  io::Aabb survey;
  survey.extend({-100.0, -50.0, -110.0});
  survey.extend({150.0, 160.0, -5.0});
  const glm::dvec3 survey_view =
      default_camera(survey, 2.0).target - default_camera(survey, 2.0).eye;
  EXPECT_GT(survey_view.x, 0.0);  // looking towards the north-east
  EXPECT_GT(survey_view.y, 0.0);
}

// The relative moves against hand-worked positions: a camera on +x at 10 m, up +z.
Camera on_x_axis() {
  Camera camera;
  camera.eye = {10.0, 0.0, 0.0};
  camera.target = {0.0, 0.0, 0.0};
  camera.up = {0.0, 0.0, 1.0};
  return camera;
}

TEST(Camera, OrbitTurnsTheEyeAboutUpAndTowardsIt) {
  // 90° counter-clockwise seen from above: +x → +y.
  const Camera turned = orbited(on_x_axis(), 90.0, 0.0);
  EXPECT_NEAR(turned.eye.x, 0.0, 1e-9);
  EXPECT_NEAR(turned.eye.y, 10.0, 1e-9);
  EXPECT_NEAR(turned.eye.z, 0.0, 1e-9);
  // 30° up: (10 cos 30°, 0, 10 sin 30°); the target stays.
  const Camera raised = orbited(on_x_axis(), 0.0, 30.0);
  EXPECT_NEAR(raised.eye.x, 10.0 * std::cos(M_PI / 6.0), 1e-9);
  EXPECT_NEAR(raised.eye.y, 0.0, 1e-9);
  EXPECT_NEAR(raised.eye.z, 5.0, 1e-9);
  EXPECT_EQ(raised.target, on_x_axis().target);
}

TEST(Camera, OrbitStopsShortOfThePole) {
  const Camera over = orbited(on_x_axis(), 0.0, 120.0);
  const double elevation = std::asin(over.eye.z / glm::length(over.eye)) * 180.0 / M_PI;
  EXPECT_NEAR(elevation, 89.0, 1e-9);
  EXPECT_GT(over.eye.x, 0.0);  // still on the near side, not flipped over
  EXPECT_NEAR(glm::length(over.eye), 10.0, 1e-9);
}

TEST(Camera, ZoomDividesTheDistanceOrTheOrthographicHeight) {
  EXPECT_NEAR(zoomed(on_x_axis(), 2.0).eye.x, 5.0, 1e-12);
  EXPECT_NEAR(zoomed(on_x_axis(), 0.5).eye.x, 20.0, 1e-12);
  Camera ortho = on_x_axis();
  ortho.ortho_height_m = 8.0;
  const Camera closer = zoomed(ortho, 4.0);
  EXPECT_EQ(*closer.ortho_height_m, 2.0);
  EXPECT_EQ(closer.eye, ortho.eye);
}

TEST(Camera, PanMovesEyeAndTargetByFractionsOfTheViewHeight) {
  Camera camera = on_x_axis();
  camera.vertical_fov_deg = 90.0;  // view height at the target: 2 · 10 · tan 45° = 20 m
  // forward −x, up +z: right = (−x) × z = +y.
  const Camera moved = panned(camera, 0.5, -0.25);
  EXPECT_NEAR(moved.target.y, 10.0, 1e-9);
  EXPECT_NEAR(moved.target.z, -5.0, 1e-9);
  EXPECT_NEAR(moved.eye.x, 10.0, 1e-9);
  EXPECT_NEAR(moved.eye.y, 10.0, 1e-9);
  EXPECT_NEAR(moved.eye.z, -5.0, 1e-9);
}

}  // namespace
}  // namespace echoslice::render
