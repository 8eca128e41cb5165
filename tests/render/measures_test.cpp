// Integrated measures: the legend's marks, depth ticks and grid lines against hand-computed
// values, and their drawing (lines and DejaVu Sans text through OpenImageIO) at the pixels
// an orthographic projection puts them.

#include "echoslice/render/core/measures.hpp"

#include <gtest/gtest.h>

#include <glm/gtc/matrix_transform.hpp>

namespace echoslice::render {
namespace {

// A track along +x, one point a metre, 2 s apart: the oldest (x = 0) 20 s old.
std::vector<TrackPoint> straight_track() {
  std::vector<TrackPoint> track;
  for (int i = 0; i <= 10; ++i) track.push_back({{double(i), 0.0, 0.0}, 20.0 - 2.0 * i});
  return track;
}

TEST(Measures, LegendMarksSitWhereTheTrackIsAsOldAsTheBandBoundary) {
  // Bands of 3 s: boundaries at 3, 6, 9, 12, 15 s old → x = (20 − age) / 2.
  const auto marks = legend_marks(straight_track(), 5, 3.0);
  ASSERT_EQ(marks.size(), 5u);
  for (std::size_t b = 0; b < marks.size(); ++b) {
    const double age = 3.0 * static_cast<double>(b + 1);
    EXPECT_DOUBLE_EQ(marks[b].age_s, age);
    EXPECT_NEAR(marks[b].position.x, (20.0 - age) / 2.0, 1e-12);
    EXPECT_EQ(marks[b].label, std::to_string(3 * (b + 1)) + " s");
  }
  // Boundaries older than the track are left out.
  EXPECT_EQ(legend_marks(straight_track(), 5, 5.0).size(), 4u);  // 5, 10, 15, 20 s
}

TEST(Measures, DepthTicksEveryTenMetresWithinTheBounds) {
  io::Aabb box;
  box.extend({0.0, 0.0, -47.0});
  box.extend({10.0, 10.0, -5.0});
  const auto ticks = depth_ticks(box, 0.0, 10.0);
  ASSERT_EQ(ticks.size(), 4u);
  for (std::size_t i = 0; i < ticks.size(); ++i) {
    EXPECT_DOUBLE_EQ(ticks[i].depth_m, 10.0 * static_cast<double>(i + 1));
    EXPECT_DOUBLE_EQ(ticks[i].position.z, -10.0 * static_cast<double>(i + 1));
    EXPECT_EQ(ticks[i].position.y, 10.0);
  }
  EXPECT_EQ(ticks[1].label, "20 m");
}

TEST(Measures, GridLinesAtMultiplesOfTenMetres) {
  io::Aabb box;
  box.extend({-12.0, 3.0, -60.0});
  box.extend({25.0, 18.0, 0.0});
  const auto lines = grid_lines(box, 40.0);
  std::vector<double> xs, ys;
  for (const Segment& s : lines) {
    EXPECT_EQ(s.from.z, -40.0);
    if (s.from.x == s.to.x) xs.push_back(s.from.x);
    if (s.from.y == s.to.y) ys.push_back(s.from.y);
  }
  EXPECT_EQ(xs, (std::vector<double>{-10.0, 0.0, 10.0, 20.0}));
  EXPECT_EQ(ys, (std::vector<double>{10.0}));
}

// Top-down orthographic view of x ∈ [−50, 50], y ∈ [−25, 25]: 4 pixels a metre.
glm::dmat4 top_down() {
  return glm::ortho(-50.0, 50.0, -25.0, 25.0, -1000.0, 1000.0) *
         glm::lookAt(glm::dvec3(0.0, 0.0, 100.0), glm::dvec3(0.0), glm::dvec3(0.0, 1.0, 0.0));
}

io::RgbaImage black(std::uint32_t w, std::uint32_t h) {
  io::RgbaImage image;
  image.width = w;
  image.height = h;
  image.pixels.assign(std::size_t{w} * h * 4, 0);
  for (std::size_t i = 3; i < image.pixels.size(); i += 4) image.pixels[i] = 255;
  return image;
}

TEST(Measures, GridSpacingInPixelsIsTheProjectionOfTenMetres) {
  MeasureFrame frame;
  frame.world_to_clip = top_down();
  frame.bounds.extend({-45.0, -20.0, -30.0});
  frame.bounds.extend({45.0, 20.0, 0.0});
  frame.grid_depth_m = 10.0;
  io::RgbaImage image = black(400, 200);
  ASSERT_TRUE(draw_measures(image, frame));
  // Lines of constant x: columns lit along the middle row, away from the y lines.
  std::vector<int> columns;
  const std::uint32_t row = 100 + 5 * 4 / 2;  // y = −2.5 m, between the y = 0 and −10 lines
  for (std::uint32_t i = 0; i < image.width; ++i) {
    if (image.at(i, row)[0] > 40) columns.push_back(static_cast<int>(i));
  }
  ASSERT_EQ(columns.size(), 9u);  // x = −40 … 40
  for (std::size_t k = 1; k < columns.size(); ++k) {
    EXPECT_NEAR(columns[k] - columns[k - 1], 10.0 * 4.0, 1.0);  // 10 m at 4 pixels a metre
  }
  EXPECT_NEAR(columns[4], 200.0, 1.0);  // x = 0 in the middle
}

TEST(Measures, LegendLabelsAppearOverTheTrackWhereItIsThatOld) {
  MeasureFrame frame;
  frame.world_to_clip = top_down();
  // 80 m of track along x, 2 m a point, 1 s apart: 40 s of history, the oldest at x = −40.
  for (int i = 0; i <= 40; ++i) frame.track.push_back({{-40.0 + 2.0 * i, 0.0, 0.0}, 40.0 - i});
  frame.bands = 4;
  frame.band_duration_s = 10.0;
  frame.band_colours = {{1, 1, 1}, {1, 0.8, 0.2}, {1, 0.5, 0.1}, {0.5, 0.2, 0.6}};
  frame.legend = true;
  io::RgbaImage image = black(400, 200);
  ASSERT_TRUE(draw_measures(image, frame));
  // The curve: the most recent band (white) at the newest end, the oldest band's colour
  // at the oldest end, on the track's row (y = 0 → row 100).
  const std::uint8_t* newest = image.at(200 + 38 * 4, 100);
  EXPECT_EQ(newest[0], 255);
  EXPECT_EQ(newest[2], 255);
  const std::uint8_t* oldest = image.at(200 - 38 * 4, 100);
  EXPECT_NEAR(oldest[0], 128, 2);
  EXPECT_NEAR(oldest[2], 153, 2);
  // Labels "10 s", "20 s", "30 s" (and "40 s" at the oldest end) centred above the marks at
  // x = 20, 0, −20 m: text pixels in a box above each, none above the gaps between them.
  auto lit_above = [&](int column) {
    int lit = 0;
    for (int j = 100 - 26; j < 100 - 10; ++j) {
      for (int i = column - 12; i <= column + 12; ++i) {
        lit += image.at(static_cast<std::uint32_t>(i), static_cast<std::uint32_t>(j))[1] > 100;
      }
    }
    return lit;
  };
  for (double x : {20.0, 0.0, -20.0}) {
    EXPECT_GT(lit_above(200 + static_cast<int>(x * 4)), 20) << "no label over x = " << x;
  }
  EXPECT_EQ(lit_above(200 + 40), 0) << "text between the marks";
}

TEST(ColourScale, LabelsTheWindowsEndsInTheStreamsDecibels) {
  const TransferFunction shape = default_transfer_function();
  const IntensityWindow window{0.25, 0.75};
  const io::DbScale db{io::DbQuantity::Sv, -90.0, -10.0};
  const ColourScale scale = colour_scale(windowed(shape, window), window, db);
  EXPECT_EQ(colour_scale_label(scale, scale.lo), "-70 dB");  // −90 + 0.25 · 80
  EXPECT_EQ(colour_scale_label(scale, scale.hi), "-30 dB");
  EXPECT_EQ(colour_scale_units(scale.db), "Sv dB");
  // The default is transparent up to 0.35 of its window: the tick sits there.
  ASSERT_TRUE(scale.visible_from.has_value());
  EXPECT_NEAR(*scale.visible_from, 0.25 + 0.35 * 0.5, 0.5 / 1024);
  const ColourScale plain = colour_scale(shape, {}, std::nullopt);
  EXPECT_EQ(colour_scale_label(plain, 0.35), "0.35");
  EXPECT_EQ(colour_scale_units(plain.db), "intensity");
}

TEST(ColourScale, TheStripShowsTheTransferFunctionsColours) {
  io::RgbaImage image;
  image.width = 384;
  image.height = 204;
  image.pixels.assign(std::size_t{384} * 204 * 4, 0);
  for (std::size_t i = 3; i < image.pixels.size(); i += 4) image.pixels[i] = 255;
  const TransferFunction shape = default_transfer_function();
  MeasureFrame frame;
  frame.colour_scale = colour_scale(shape, {}, std::nullopt);
  ASSERT_TRUE(draw_measures(image, frame));
  const auto [x0, y0, x1, y1] = colour_scale_strip_rect(image.width, image.height);
  ASSERT_GT(x1 - x0, 50);
  double most_opaque = 0.0;
  for (const TransferPoint& p : shape.points()) most_opaque = std::max(most_opaque, p.rgba.a);
  // At the strip's last column the most opaque colour, nearly unblended (the top entry's
  // opacity 0.8 is the most opaque): the transfer function's own colour, within the 8-bit
  // rounding and the backing (12 % grey) it is blended over.
  const glm::dvec4 top = shape.evaluate(1.0);
  const double a = top.a / most_opaque;
  const std::uint8_t* p = image.at(static_cast<std::uint32_t>(x1 - 1), (y0 + y1) / 2);
  for (int c = 0; c < 3; ++c) {
    EXPECT_NEAR(p[c] / 255.0, top[c] * a + 0.12 * (1.0 - a), 2.0 / 255) << "channel " << c;
  }
  // Its first column is clear: the backing alone.
  const std::uint8_t* q = image.at(static_cast<std::uint32_t>(x0), (y0 + y1) / 2);
  EXPECT_NEAR(q[0] / 255.0, 0.12, 2.0 / 255);
  // Labels were drawn beneath it.
  int label_pixels = 0;
  for (std::uint32_t y = static_cast<std::uint32_t>(y1 + 2); y < image.height; ++y) {
    for (std::uint32_t x = static_cast<std::uint32_t>(x0); x < static_cast<std::uint32_t>(x1);
         ++x) {
      label_pixels += image.at(x, y)[0] > 128 ? 1 : 0;
    }
  }
  EXPECT_GT(label_pixels, 20);
}

}  // namespace
}  // namespace echoslice::render
