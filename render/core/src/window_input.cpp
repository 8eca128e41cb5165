#include "echoslice/render/core/window_input.hpp"

#include <algorithm>

namespace echoslice::render {

PresentedRect fit_rect(std::uint32_t image_width, std::uint32_t image_height,
                       std::uint32_t window_width, std::uint32_t window_height) {
  if (image_width == 0 || image_height == 0 || window_width == 0 || window_height == 0) return {};
  const double scale = std::min(static_cast<double>(window_width) / image_width,
                                static_cast<double>(window_height) / image_height);
  const double w = image_width * scale;
  const double h = image_height * scale;
  return {(window_width - w) / 2.0, (window_height - h) / 2.0, w, h};
}

}  // namespace echoslice::render
