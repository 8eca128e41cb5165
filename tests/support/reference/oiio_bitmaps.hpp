#pragma once
// Bitmaps written with OpenImageIO directly, independently of echoslice's own writer.

#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include <OpenImageIO/imageio.h>

namespace echoslice::testing {

template <class T>
void write_oiio_image(const std::filesystem::path& file, int width, int height, int channels,
                      OIIO::TypeDesc type, const std::vector<T>& values) {
  auto out = OIIO::ImageOutput::create(file.string());
  if (!out) throw std::runtime_error("no OIIO writer for " + file.string());
  OIIO::ImageSpec spec(width, height, channels, type);
  if (!out->open(file.string(), spec) || !out->write_image(type, values.data()) || !out->close()) {
    throw std::runtime_error("OIIO failed to write " + file.string() + ": " + out->geterror());
  }
}

inline void write_grey_u8(const std::filesystem::path& file, int width, int height,
                          std::uint8_t base = 0) {
  std::vector<std::uint8_t> values(static_cast<std::size_t>(width * height));
  for (std::size_t i = 0; i < values.size(); ++i) values[i] = static_cast<std::uint8_t>(base + i);
  write_oiio_image(file, width, height, 1, OIIO::TypeDesc::UINT8, values);
}

}  // namespace echoslice::testing
