// CIELAB ↔ sRGB against published values, and the shadow palette's geometry (Paper B).

#include "echoslice/render/core/cielab.hpp"

#include <gtest/gtest.h>

#include <glm/geometric.hpp>

namespace echoslice::render {
namespace {

glm::dvec3 rgb255(double r, double g, double b) { return glm::dvec3(r, g, b) / 255.0; }

void expect_near(const glm::dvec3& a, const glm::dvec3& b, double tolerance) {
  EXPECT_NEAR(a.x, b.x, tolerance);
  EXPECT_NEAR(a.y, b.y, tolerance);
  EXPECT_NEAR(a.z, b.z, tolerance);
}

TEST(Cielab, MatchesPublishedSrgbD50Values) {
  // Bruce Lindbloom's calculator (sRGB, D50 reference white, Bradford adaptation), which
  // Photoshop's Lab mode agrees with to the units it shows.
  expect_near(srgb_to_lab(rgb255(255, 255, 255)), {100.0, 0.0, 0.0}, 0.01);
  expect_near(srgb_to_lab(rgb255(255, 0, 0)), {54.2917, 80.8125, 69.8851}, 0.02);
  expect_near(srgb_to_lab(rgb255(0, 0, 255)), {29.5676, 68.2986, -112.0294}, 0.02);
  expect_near(srgb_to_lab(rgb255(0, 0, 0)), {0.0, 0.0, 0.0}, 1e-9);
}

TEST(Cielab, ReproducesPaperBsShadowColours) {
  // Paper B, Fig. 3: CIELAB (24, −16, −39) = RGB (0, 66, 116); (24, 0, 0) = (57, 57, 57);
  // (5, 0, 0) = (17, 17, 17) as printed (the exact sRGB value is 18.2: within 1.5).
  expect_near(lab_to_srgb({24.0, -16.0, -39.0}) * 255.0, {0.0, 66.0, 116.0}, 1.0);
  expect_near(lab_to_srgb({24.0, 0.0, 0.0}) * 255.0, {57.0, 57.0, 57.0}, 0.5);
  expect_near(lab_to_srgb({5.0, 0.0, 0.0}) * 255.0, {17.0, 17.0, 17.0}, 1.5);
}

TEST(Cielab, RoundTripsInsideTheGamut) {
  for (double r : {0.0, 0.2, 0.5, 0.9}) {
    for (double g : {0.1, 0.6, 1.0}) {
      for (double b : {0.0, 0.4, 0.8}) {
        expect_near(lab_to_srgb(srgb_to_lab({r, g, b})), {r, g, b}, 1e-6);
      }
    }
  }
}

TEST(Cielab, PaletteColoursAreEquidistantWithEqualLuminanceSteps) {
  const glm::dvec3 object{60.0, 0.0, 0.0};
  const auto palette = shadow_palette(object, 55.0, {-16.0, -39.0});
  ASSERT_EQ(palette.size(), 6u);
  expect_near(palette[0], {5.0, 0.0, 0.0}, 1e-12);  // S0: the dark grey of Paper B
  for (std::size_t i = 0; i < palette.size(); ++i) {
    EXPECT_NEAR(glm::length(palette[i] - object), 55.0, 1e-9) << "S" << i;
    if (i > 0) {
      EXPECT_NEAR(palette[i].x - palette[i - 1].x, 11.0, 1e-9) << "S" << i;
    }
    // The chromatic shift keeps the hue: (a*, b*) ∥ (−16, −39).
    EXPECT_NEAR(palette[i].y * -39.0 - palette[i].z * -16.0, 0.0, 1e-9);
  }
  EXPECT_NEAR(palette[5].x, 60.0, 1e-9);  // the last is as light as the object
  // The paper's blue, L* 24, lies between S1 and S2: the recommended blend.
  EXPECT_GT(24.0, palette[1].x);
  EXPECT_LT(24.0, palette[2].x);
}

}  // namespace
}  // namespace echoslice::render
