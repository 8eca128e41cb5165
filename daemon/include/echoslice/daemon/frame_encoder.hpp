#pragma once
// Rendered frames as image files in memory, for the HTTP endpoints. JPEG through
// libjpeg-turbo (1.8 ms for a 768×407 frame against OpenImageIO's 2.5 ms: docs/protocol.md,
// "HTTP"), PNG through OpenImageIO.

#include <string>

#include "echoslice/io/result.hpp"
#include "echoslice/io/rgba_image.hpp"

namespace echoslice::daemon {

// Baseline JPEG of the image's RGB (alpha dropped), quality 1–100.
io::Result<std::string> encode_jpeg(const io::RgbaImage& image, int quality);
// 8-bit RGBA PNG.
io::Result<std::string> encode_png(const io::RgbaImage& image);

}  // namespace echoslice::daemon
