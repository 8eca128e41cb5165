// Transfer functions: the file format users write, piecewise-linear evaluation, errors.

#include "echoslice/render/core/transfer_function.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace echoslice::render {
namespace {

using ::testing::HasSubstr;

constexpr const char* kIssueExample = R"(
reference_spacing = 0.5            # metres: the path length the opacities below refer to
# [intensity, r, g, b, opacity], intensity ascending in [0, 1], linear interpolation
points = [[0.0, 0.0, 0.0, 0.0, 0.0], [0.2, 0.1, 0.3, 0.9, 0.0], [1.0, 1.0, 0.9, 0.5, 0.6]]
)";

TEST(TransferFunction, ParsesTheDocumentedFormatAndInterpolatesLinearly) {
  auto tf = TransferFunction::parse(kIssueExample, "example.toml");
  ASSERT_TRUE(tf.ok()) << tf.error().message;
  EXPECT_EQ(tf->reference_spacing_m(), 0.5);
  ASSERT_EQ(tf->points().size(), 3u);
  // Halfway between 0.2 and 1.0: the mean of the two points.
  const glm::dvec4 mid = tf->evaluate(0.6);
  EXPECT_NEAR(mid.r, 0.55, 1e-12);
  EXPECT_NEAR(mid.g, 0.6, 1e-12);
  EXPECT_NEAR(mid.b, 0.7, 1e-12);
  EXPECT_NEAR(mid.a, 0.3, 1e-12);
  EXPECT_EQ(tf->evaluate(-1.0), tf->evaluate(0.0));  // constant beyond the ends
  EXPECT_EQ(tf->evaluate(2.0).a, 0.6);
  EXPECT_TRUE(tf->transparent_over(0.0, 0.2));
  EXPECT_FALSE(tf->transparent_over(0.1, 0.3));
}

TEST(TransferFunction, TableHoldsTheFunctionAtEvenlySpacedIntensities) {
  auto tf = TransferFunction::parse(kIssueExample, "example.toml");
  ASSERT_TRUE(tf.ok());
  const auto table = tf->tabulate(11);
  ASSERT_EQ(table.size(), 44u);
  EXPECT_FLOAT_EQ(table[4 * 2 + 2], 0.9f);   // intensity 0.2, blue
  EXPECT_FLOAT_EQ(table[4 * 10 + 3], 0.6f);  // intensity 1.0, opacity
}

TEST(TransferFunction, ErrorsNameFileLineAndWhatIsAccepted) {
  auto unsorted = TransferFunction::parse(
      "reference_spacing = 1.0\npoints = [[0.5, 0, 0, 0, 0],\n  [0.4, 0, 0, 0, 0]]\n", "tf.toml");
  ASSERT_FALSE(unsorted.ok());
  EXPECT_THAT(
      unsorted.error().message,
      HasSubstr("tf.toml:3: points[1] intensity 0.4 is not above the previous point's 0.5"));
  auto no_spacing = TransferFunction::parse("points = [[0, 0, 0, 0, 0]]\n", "tf.toml");
  ASSERT_FALSE(no_spacing.ok());
  EXPECT_THAT(no_spacing.error().message, HasSubstr("reference_spacing must be a positive number"));
  auto out_of_range =
      TransferFunction::parse("reference_spacing = 1\npoints = [[0, 0, 0, 1.5, 0]]\n", "tf.toml");
  ASSERT_FALSE(out_of_range.ok());
  EXPECT_THAT(out_of_range.error().message, HasSubstr("points[0][3] must be a number in [0, 1]"));
  auto typo = TransferFunction::parse(
      "reference_spacing = 1\npoints = [[0, 0, 0, 0, 0]]\nopacity_scale = 2\n", "tf.toml");
  ASSERT_FALSE(typo.ok());
  EXPECT_THAT(typo.error().message, HasSubstr("tf.toml:3: unknown key 'opacity_scale'"));
  // An integer beyond what a double holds exactly is a number like any other, judged by the
  // range check, not an exception out of the reader (toml++ gives no value<double>() for it).
  auto huge = TransferFunction::parse(
      "reference_spacing = 1\npoints = [[0, 0, 0, 9007199254740993, 0]]\n", "tf.toml");
  ASSERT_FALSE(huge.ok());
  EXPECT_THAT(huge.error().message,
              HasSubstr("tf.toml:2: points[0][3] must be a number in [0, 1]"));
  auto huge_spacing = TransferFunction::parse(
      "reference_spacing = 9007199254740993\npoints = [[0, 0, 0, 0, 0]]\n", "tf.toml");
  ASSERT_TRUE(huge_spacing.ok()) << huge_spacing.error().message;
  EXPECT_DOUBLE_EQ(huge_spacing.value().reference_spacing_m(), 9007199254740992.0);
}

TEST(TransferFunction, ShippedPresetsEqualTheBuiltIns) {
  for (const auto& [file, builtin] :
       {std::pair{"default.toml", default_transfer_function()},
        std::pair{"ultrasound.toml", ultrasound_transfer_function()}}) {
    auto preset =
        TransferFunction::from_file(std::string(ECHOSLICE_CONFIG_DIR "/transfer/") + file);
    ASSERT_TRUE(preset.ok()) << preset.error().message;
    EXPECT_EQ(preset->reference_spacing_m(), builtin.reference_spacing_m()) << file;
    ASSERT_EQ(preset->points().size(), builtin.points().size()) << file;
    for (std::size_t i = 0; i < builtin.points().size(); ++i) {
      EXPECT_EQ(preset->points()[i].intensity, builtin.points()[i].intensity) << file;
      EXPECT_EQ(preset->points()[i].rgba, builtin.points()[i].rgba) << file;
    }
  }
  for (const char* name : {"schools", "ultrasound"}) {
    EXPECT_TRUE(
        TransferFunction::from_file(std::string(ECHOSLICE_CONFIG_DIR "/transfer/") + name + ".toml")
            .ok())
        << name;
  }
}

TEST(TransferFunction, ThresholdClearsEverythingAtAndBelowItAndKeepsTheRest) {
  const TransferFunction base = default_transfer_function();
  const TransferFunction cut = base.thresholded(0.6);
  const double step = 1.0 / (kTransferTableSize - 1);
  for (double i : {0.0, 0.3, 0.55, 0.6}) EXPECT_EQ(cut.evaluate(i).a, 0.0) << i;
  for (double i : {0.6 + step, 0.7, 0.75, 0.9, 1.0}) {
    EXPECT_NEAR(cut.evaluate(i).a, base.evaluate(i).a, 1e-12) << i;
    EXPECT_NEAR(cut.evaluate(i).r, base.evaluate(i).r, 1e-12) << i;
  }
  EXPECT_TRUE(cut.transparent_over(0.0, 0.6));
  EXPECT_FALSE(cut.transparent_over(0.0, 0.61));
  EXPECT_EQ(cut.reference_spacing_m(), base.reference_spacing_m());
  // Below the function's own transparent range a threshold changes nothing visible.
  const TransferFunction low = base.thresholded(0.2);
  for (double i = 0.0; i <= 1.0; i += 0.01) {
    EXPECT_NEAR(low.evaluate(i).a, base.evaluate(i).a, 1e-12) << i;
  }
  EXPECT_EQ(base.thresholded(0.0).points().size(), base.points().size());
  EXPECT_TRUE(base.thresholded(1.0).transparent_over(0.0, 1.0));
}

}  // namespace
}  // namespace echoslice::render
