#include "echoslice/filter/float_image.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "echoslice/io/core/assert.hpp"

namespace echoslice::filter {

FloatImage intensities(const io::Scan& scan, const io::PixelRect& rect) {
  ECHOSLICE_ASSERT(rect.x + rect.width <= scan.width && rect.y + rect.height <= scan.height,
                   "intensities: rectangle outside the scan");
  FloatImage image(rect.width, rect.height);
  for (std::uint32_t v = 0; v < rect.height; ++v) {
    for (std::uint32_t u = 0; u < rect.width; ++u) {
      image.at(u, v) = scan.intensity(rect.x + u, rect.y + v);
    }
  }
  return image;
}

void store_intensities(const FloatImage& image, const io::PixelRect& rect, io::Scan& scan) {
  ECHOSLICE_ASSERT(image.width == rect.width && image.height == rect.height,
                   "store_intensities: image and rectangle differ in size");
  ECHOSLICE_ASSERT(rect.x + rect.width <= scan.width && rect.y + rect.height <= scan.height,
                   "store_intensities: rectangle outside the scan");
  const std::size_t bytes = io::bytes_per_pixel(scan.pixel_format);
  for (std::uint32_t v = 0; v < rect.height; ++v) {
    for (std::uint32_t u = 0; u < rect.width; ++u) {
      const float value = image.at(u, v);
      std::uint8_t* out =
          scan.pixels.data() + (std::size_t{rect.y + v} * scan.width + rect.x + u) * bytes;
      switch (scan.pixel_format) {
        case io::PixelFormat::U8:
          *out = static_cast<std::uint8_t>(std::lround(std::clamp(value, 0.0f, 1.0f) * 255.0f));
          break;
        case io::PixelFormat::U16: {
          const auto stored =
              static_cast<std::uint16_t>(std::lround(std::clamp(value, 0.0f, 1.0f) * 65535.0f));
          std::memcpy(out, &stored, 2);
          break;
        }
        case io::PixelFormat::F32:
          std::memcpy(out, &value, 4);
          break;
      }
    }
  }
}

}  // namespace echoslice::filter
