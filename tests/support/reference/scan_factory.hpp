#pragma once
// Small valid scans for tests, built by hand (not by the code under test).

#include <cstdint>
#include <cstring>
#include <vector>

#include "echoslice/io/core/scan.hpp"

namespace echoslice::testing {

// A width × height scan whose pixel (u, v) holds a distinct value per pixel format, with an
// identity pose and 1 mm Cartesian pixels.
inline io::Scan make_scan(std::uint32_t width = 8, std::uint32_t height = 6,
                          io::PixelFormat format = io::PixelFormat::U8) {
  io::Scan scan;
  scan.sequence = 7;
  scan.timestamp_s = 12.5;
  scan.geometry = io::CartesianGeometry{{1e-3, 1e-3}, {0.0, 0.0}};
  scan.pixel_format = format;
  scan.width = width;
  scan.height = height;
  scan.pixels.resize(static_cast<std::size_t>(width) * height * io::bytes_per_pixel(format));
  for (std::uint32_t i = 0; i < width * height; ++i) {
    switch (format) {
      case io::PixelFormat::U8:
        scan.pixels[i] = static_cast<std::uint8_t>((i * 37u + 11u) & 0xffu);
        break;
      case io::PixelFormat::U16: {
        const auto value = static_cast<std::uint16_t>((i * 4099u + 17u) & 0xffffu);
        std::memcpy(scan.pixels.data() + 2 * i, &value, 2);
        break;
      }
      case io::PixelFormat::F32: {
        // Values with full mantissas, so any rounding on the way would show.
        const float value = static_cast<float>(i) * 0.0123456789f + 1.0f / 3.0f;
        std::memcpy(scan.pixels.data() + 4 * i, &value, 4);
        break;
      }
    }
  }
  return scan;
}

// Places a scan of one-metre Cartesian pixels in the vertical plane y = `y`, taken at
// `timestamp`: plane x → world x, plane y → world −z, so pixel (u, v) sits at
// x = u + ½, z = −(v + ½) — the GL tests' scenes of parallel slabs seen along +y.
inline void place_in_vertical_plane(io::Scan& scan, double y, double timestamp) {
  scan.timestamp_s = timestamp;
  scan.geometry = io::CartesianGeometry{{1.0, 1.0}, {0.0, 0.0}};
  scan.pose = glm::dmat4(1.0);
  scan.pose[1] = glm::dvec4(0, 0, -1, 0);
  scan.pose[2] = glm::dvec4(0, 1, 0, 0);
  scan.pose[3] = glm::dvec4(0, y, 0, 1);
}

}  // namespace echoslice::testing
