#include "echoslice/io/core/pixel_format.hpp"

namespace echoslice::io {

bool is_supported(PixelFormat format) {
  switch (format) {
    case PixelFormat::U8:
    case PixelFormat::U16:
    case PixelFormat::F32:
      return true;
  }
  return false;
}

std::size_t bytes_per_pixel(PixelFormat format) {
  switch (format) {
    case PixelFormat::U8:
      return 1;
    case PixelFormat::U16:
      return 2;
    case PixelFormat::F32:
      return 4;
  }
  return 0;
}

std::string_view to_string(PixelFormat format) {
  switch (format) {
    case PixelFormat::U8:
      return "u8";
    case PixelFormat::U16:
      return "u16";
    case PixelFormat::F32:
      return "f32";
  }
  return "unsupported";
}

std::optional<PixelFormat> parse_pixel_format(std::string_view name) {
  for (PixelFormat format : {PixelFormat::U8, PixelFormat::U16, PixelFormat::F32}) {
    if (name == to_string(format)) return format;
  }
  return std::nullopt;
}

}  // namespace echoslice::io
