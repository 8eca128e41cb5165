#pragma once
// Issue 22's measures of what a new user sees, computed from a rendered image over a black
// background: a pixel is lit when some channel exceeds 8/255.

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <vector>

#include <string>

#include <gtest/gtest.h>

#include "echoslice/io/core/rgba_image.hpp"

namespace echoslice::testing {

struct ViewMeasures {
  double fill = 0.0;          // the lit box along the view's limiting axis, of the view
  double box_width = 0.0;     // the lit box's width, of the view's
  double lit_in_box = 0.0;    // fraction of the box's pixels that are lit
  int brightest_percent = 0;  // the darkest of the brightest 1 % of lit pixels (max channel)
};

inline ViewMeasures measure_view(const io::RgbaImage& image) {
  std::uint32_t x0 = image.width, x1 = 0, y0 = image.height, y1 = 0;
  std::vector<int> lit_values;
  for (std::uint32_t y = 0; y < image.height; ++y) {
    for (std::uint32_t x = 0; x < image.width; ++x) {
      const std::uint8_t* p = image.at(x, y);
      const int brightest = std::max({p[0], p[1], p[2]});
      if (brightest <= 8) continue;
      lit_values.push_back(brightest);
      x0 = std::min(x0, x);
      x1 = std::max(x1, x + 1);
      y0 = std::min(y0, y);
      y1 = std::max(y1, y + 1);
    }
  }
  ViewMeasures m;
  if (lit_values.empty()) return m;
  const double w = x1 - x0, h = y1 - y0;
  m.box_width = w / image.width;
  m.fill = std::max(w / image.width, h / image.height);
  m.lit_in_box = static_cast<double>(lit_values.size()) / (w * h);
  std::sort(lit_values.begin(), lit_values.end(), std::greater<>());
  m.brightest_percent = lit_values[std::max<std::size_t>(1, lit_values.size() / 100) - 1];
  return m;
}

// What the view is of, for the criteria that apply to it.
struct ViewKind {
  bool volumetric = true;  // ≥ 20 scans
  bool kongsberg = false;  // a Kongsberg file's few pings, seen face-on
  // Thin reflectors in a clear phantom (the N-wire sweep): the wires are what is there, and
  // lighting the gel around them to fill the box would hide them — the 40 % does not apply
  // (docs/rendering.md, "Defaults").
  bool sparse = false;
  // The synthetic sonar seen from the side: the lit box runs from the school to the seabed,
  // while the framing keeps the swath's water column above it in view (its plankton layer is
  // visible where the school is not). Until issue 23 the transducer's ringing band, drawn
  // along the track at the top, stretched the lit box to 0.72 of the height; with it cut as
  // sonar's near field the box fills 0.60 (measured), and 0.55 is asked.
  double fill = 0.7;
};

// Issue 22's thresholds: the lit box fills ≥ 70 % of the limiting axis; a volume lights
// ≥ 40 % of its box and its brightest 1 % reach 160/255; a Kongsberg file's seabed spans
// ≥ 60 % of the width.
inline void expect_default_view(const ViewMeasures& m, const ViewKind& kind,
                                const std::string& where) {
  std::fprintf(stderr, "%s: fill %.2f, box width %.2f, lit in box %.2f, brightest 1 %% %d\n",
               where.c_str(), m.fill, m.box_width, m.lit_in_box, m.brightest_percent);
  EXPECT_GE(m.fill, kind.fill) << where;
  if (kind.volumetric) {
    if (!kind.sparse) {
      EXPECT_GE(m.lit_in_box, 0.4) << where;
    }
    EXPECT_GE(m.brightest_percent, 160) << where;
  }
  if (kind.kongsberg) {
    EXPECT_GE(m.box_width, 0.6) << where << ": the seabed across the view";
  }
}

}  // namespace echoslice::testing
