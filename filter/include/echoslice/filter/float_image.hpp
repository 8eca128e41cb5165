#pragma once
// A single-channel float image: the filters' working copy of a scan's intensities.

#include <cstdint>
#include <vector>

#include "echoslice/io/core/scan.hpp"

namespace echoslice::filter {

struct FloatImage {
  std::uint32_t width = 0;
  std::uint32_t height = 0;
  std::vector<float> values;  // row-major, row 0 first

  FloatImage() = default;
  FloatImage(std::uint32_t w, std::uint32_t h, float fill = 0.0f)
      : width(w), height(h), values(static_cast<std::size_t>(w) * h, fill) {}

  float& at(std::uint32_t u, std::uint32_t v) { return values[std::size_t{v} * width + u]; }
  float at(std::uint32_t u, std::uint32_t v) const { return values[std::size_t{v} * width + u]; }
};

// The rectangle `rect` of the scan as intensities (u8 / 255, u16 / 65535, f32 as stored).
FloatImage intensities(const io::Scan& scan, const io::PixelRect& rect);
// Writes `image` into the rectangle `rect` of the scan in its pixel format (u8 and u16
// rounded to nearest and clamped to [0, 1]; f32 as is).
void store_intensities(const FloatImage& image, const io::PixelRect& rect, io::Scan& scan);

}  // namespace echoslice::filter
