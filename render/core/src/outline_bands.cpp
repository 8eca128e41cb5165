#include <algorithm>

#include "echoslice/render/core/render_settings.hpp"

namespace echoslice::render {

std::vector<glm::dvec3> default_band_colours(std::uint32_t bands) {
  // From the highest contrast against a dark background (the most recent band) down.
  const std::vector<glm::dvec3> ramp = {{1.0, 1.0, 1.0},  {1.0, 0.85, 0.2}, {1.0, 0.5, 0.1},
                                        {0.85, 0.2, 0.2}, {0.55, 0.2, 0.6}, {0.35, 0.25, 0.5}};
  std::vector<glm::dvec3> colours;
  for (std::uint32_t i = 0; i < bands; ++i) {
    // Spread the ramp over the bands asked for, first and last kept.
    const double last = static_cast<double>(ramp.size() - 1);
    const double at = bands == 1 ? 0.0 : static_cast<double>(i) * last / (bands - 1);
    const auto lo = static_cast<std::size_t>(at);
    const std::size_t hi = std::min(lo + 1, ramp.size() - 1);
    const double t = at - static_cast<double>(lo);
    colours.push_back((1.0 - t) * ramp[lo] + t * ramp[hi]);
  }
  return colours;
}

}  // namespace echoslice::render
