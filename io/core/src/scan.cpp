#include "echoslice/io/core/scan.hpp"

#include <cstring>

#include "echoslice/io/core/assert.hpp"

namespace echoslice::io {

PixelRect Scan::valid_rect() const { return valid_extent.value_or(PixelRect{0, 0, width, height}); }

float Scan::intensity(std::uint32_t u, std::uint32_t v) const {
  ECHOSLICE_ASSERT(u < width && v < height, "pixel outside the image");
  const std::size_t index = static_cast<std::size_t>(v) * width + u;
  ECHOSLICE_ASSERT((index + 1) * bytes_per_pixel(pixel_format) <= pixels.size(),
                   "pixel payload shorter than the image");
  switch (pixel_format) {
    case PixelFormat::U8:
      return static_cast<float>(pixels[index]) / 255.0f;
    case PixelFormat::U16: {
      std::uint16_t value;
      std::memcpy(&value, pixels.data() + 2 * index, 2);
      return static_cast<float>(value) / 65535.0f;
    }
    case PixelFormat::F32: {
      float value;
      std::memcpy(&value, pixels.data() + 4 * index, 4);
      return value;
    }
  }
  ECHOSLICE_ASSERT(false, "unsupported pixel format");
  return 0.0f;
}

double pose_element(const glm::dmat4& pose, int row_major_index) {
  ECHOSLICE_ASSERT(row_major_index >= 0 && row_major_index < 16, "pose index out of range");
  return pose[row_major_index % 4][row_major_index / 4];
}

void set_pose_element(glm::dmat4& pose, int row_major_index, double value) {
  ECHOSLICE_ASSERT(row_major_index >= 0 && row_major_index < 16, "pose index out of range");
  pose[row_major_index % 4][row_major_index / 4] = value;
}

}  // namespace echoslice::io
