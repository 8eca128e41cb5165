#pragma once
// Pixel formats of scan intensities and their normalisation to [0, 1].

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string_view>

namespace echoslice::io {

// Stored as given by the source. The enum's values are internal: a format's code on the wire
// is the document's (docs/protocol.md; wire_pixel_format in wire_protocol.hpp).
enum class PixelFormat : std::uint8_t {
  U8 = 1,   // intensity = value / 255
  U16 = 2,  // intensity = value / 65535
  F32 = 3,  // intensity = value as stored
};

bool is_supported(PixelFormat format);
std::size_t bytes_per_pixel(PixelFormat format);
std::string_view to_string(PixelFormat format);  // "u8", "u16", "f32"
std::optional<PixelFormat> parse_pixel_format(std::string_view name);

}  // namespace echoslice::io
