#pragma once
// The scan: one posed 2D acoustic image (a sonar ping, an ultrasound frame).

#include <cstdint>
#include <optional>
#include <vector>

#include <glm/mat4x4.hpp>

#include "echoslice/io/core/pixel_format.hpp"
#include "echoslice/io/core/scan_geometry.hpp"
#include "echoslice/io/core/scan_metadata.hpp"

namespace echoslice::io {

// A rectangle of pixels: columns [x, x + width), rows [y, y + height).
struct PixelRect {
  std::uint32_t x = 0;
  std::uint32_t y = 0;
  std::uint32_t width = 0;
  std::uint32_t height = 0;

  bool operator==(const PixelRect&) const = default;
};

struct Scan {
  std::uint64_t sequence = 0;  // assigned by the source
  double timestamp_s = 0.0;    // source clock
  // Image plane (metres, z = 0 on the plane) → world (metres, z up). Column-major as in GLM:
  // pose[column][row]; files store it row-major (docs/formats.md).
  glm::dmat4 pose{1.0};
  ScanGeometry geometry;
  PixelFormat pixel_format = PixelFormat::U8;
  std::uint32_t width = 0;
  std::uint32_t height = 0;
  // Row-major, row 0 first, tightly packed, native byte order; width·height·bytes_per_pixel.
  std::vector<std::uint8_t> pixels;
  // The part of the image that holds data (an ultrasound clip rectangle); none = all of it.
  std::optional<PixelRect> valid_extent;
  // What the stream is and what its intensities mean (modality, dB scale).
  ScanMetadata metadata = {};
  // The sea bottom per column (beam), where the sounder detected it: its range in metres as
  // the geometry measures rows (ρ from a fan's apex; y in a cartesian image's plane), NaN for
  // a beam without a detection. Empty: none given; else one value per column.
  std::vector<float> bottom_range_m;
  // The first scan of a new survey over the same ground (a looping replay's next lap): the
  // store lets go of the scans before it, so laps never pile up in one place. Local to a
  // process: not on the wire.
  bool starts_survey = false;

  PixelRect valid_rect() const;
  // Intensity of pixel (u, v) normalised to [0, 1] (u8 / 255, u16 / 65535, f32 as stored).
  float intensity(std::uint32_t u, std::uint32_t v) const;
};

// Pose element by its row-major index 0..15, the order files and messages use.
double pose_element(const glm::dmat4& pose, int row_major_index);
void set_pose_element(glm::dmat4& pose, int row_major_index, double value);

}  // namespace echoslice::io
