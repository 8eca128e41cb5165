#pragma once
// Greyscale bitmaps through OpenImageIO: 8-bit, 16-bit, half and float, one channel.

#include <cstdint>
#include <filesystem>
#include <vector>

#include "echoslice/io/core/pixel_format.hpp"
#include "echoslice/io/core/result.hpp"

namespace echoslice::io::detail {

struct Bitmap {
  std::uint32_t width = 0;
  std::uint32_t height = 0;
  PixelFormat pixel_format = PixelFormat::U8;
  std::vector<std::uint8_t> pixels;  // row 0 first, native byte order
};

// Half-float files are widened to f32. Anything else than one channel of uint8, uint16,
// half or float is an error naming what the file holds.
Result<Bitmap> read_bitmap(const std::filesystem::path& file);

// Writes through a temporary name (NAME.partial.EXT) and a rename.
Status write_bitmap(const std::filesystem::path& file, std::uint32_t width, std::uint32_t height,
                    PixelFormat pixel_format, const std::vector<std::uint8_t>& pixels);

}  // namespace echoslice::io::detail
