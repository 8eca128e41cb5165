#pragma once
// Issue 22's measures of what a new user sees, computed from a rendered image over a black
// background: a pixel is lit when some channel exceeds 8/255.

#include <algorithm>
#include <cstdint>
#include <functional>
#include <vector>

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

}  // namespace echoslice::testing
