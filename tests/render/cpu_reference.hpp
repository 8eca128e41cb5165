#pragma once
// An independent CPU statement of docs/rendering.md, for the GL tests only: ray marching per
// pixel through the same planes, polygons and optical model, in double precision. It shares
// the GL-free reconstruction geometry (pairing, hexahedra, plane slicing — tested on their own
// against brute-force references) but none of the renderer's sampling, classification,
// compositing or camera code.

#include <vector>

#include "echoslice/io/core/rgba_image.hpp"
#include "echoslice/io/core/scan.hpp"
#include "echoslice/render/core/render_settings.hpp"

namespace echoslice::testing {

struct ReferenceFrame {
  io::RgbaImage image;
  std::vector<double> alpha;  // A_acc per pixel, before the background
};

// Renders `scans` (inserted in order into a store of `capacity`) as the renderer would.
ReferenceFrame render_reference(const std::vector<io::Scan>& scans, std::uint32_t capacity,
                                const render::RenderSettings& settings,
                                std::uint32_t tile_grid = 1);

}  // namespace echoslice::testing
