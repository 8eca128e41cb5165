#pragma once
// A rendered frame: 8-bit RGBA, row 0 at the top, tightly packed.

#include <cstdint>
#include <filesystem>
#include <vector>

#include "echoslice/io/core/result.hpp"

namespace echoslice::io {

struct RgbaImage {
  std::uint32_t width = 0;
  std::uint32_t height = 0;
  std::vector<std::uint8_t> pixels;  // width·height·4 bytes

  std::uint8_t* at(std::uint32_t x, std::uint32_t y) {
    return pixels.data() + 4 * (std::size_t{y} * width + x);
  }
  const std::uint8_t* at(std::uint32_t x, std::uint32_t y) const {
    return pixels.data() + 4 * (std::size_t{y} * width + x);
  }
};

// Writes the image through OpenImageIO in the format its extension names (.png, .tif, .exr,
// .jpg, ...), via a temporary name and a rename.
Status write_image(const std::filesystem::path& file, const RgbaImage& image);
Result<RgbaImage> read_image(const std::filesystem::path& file);

}  // namespace echoslice::io
