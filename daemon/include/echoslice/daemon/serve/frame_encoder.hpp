#pragma once
// Rendered frames as image files in memory, for the HTTP endpoints. JPEG through
// libjpeg-turbo's TurboJPEG API (1.8 ms for a 768×407 frame against OpenImageIO's 2.5 ms:
// docs/protocol.md, "HTTP"), PNG through OpenImageIO.

#include <cstdint>
#include <string>
#include <string_view>

#include "echoslice/io/core/result.hpp"
#include "echoslice/io/core/rgba_image.hpp"

namespace echoslice::daemon {

// Baseline JPEG of the image's RGB (alpha dropped), quality 1–100.
io::Result<std::string> encode_jpeg(const io::RgbaImage& image, int quality);
// 8-bit RGBA PNG.
io::Result<std::string> encode_png(const io::RgbaImage& image);
// A JPEG as RGBA (alpha 255), for clients of the frame streams (the viewer's remote mode);
// images with a side over `max_side` are refused before their pixels are allocated.
io::Result<io::RgbaImage> decode_jpeg(std::string_view bytes, std::uint32_t max_side = 8192);

}  // namespace echoslice::daemon
