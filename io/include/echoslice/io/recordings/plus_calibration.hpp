#pragma once
// The calibration of a tracked ultrasound probe, read from a PLUS toolkit device-set XML
// (docs/formats.md, "PLUS sequence metafiles").

#include <array>
#include <filesystem>
#include <optional>
#include <vector>

#include <glm/mat4x4.hpp>

#include "echoslice/io/core/result.hpp"
#include "echoslice/io/core/scan.hpp"

namespace echoslice::io {

// PLUS's clipping fan, in image pixels: the angle of pixel (x, y) is
// atan2(x − origin_x, y − origin_y) (0 along +y, away from the transducer; positive toward +x),
// its radius the distance to the origin.
struct PlusFan {
  double angle_start_deg = 0.0;
  double angle_stop_deg = 0.0;
  std::array<double, 2> origin_px{0.0, 0.0};
  double radius_start_px = 0.0;
  double radius_stop_px = 500.0;  // PLUS's default

  bool contains(double x_px, double y_px) const;
};

struct PlusCalibration {
  std::filesystem::path file;
  // Image pixels → probe millimetres, with the pixel scale in it (PLUS's ImageToProbe).
  glm::dmat4 image_to_probe_mm{1.0};
  std::optional<PixelRect> clip_rect;  // VolumeReconstruction ClipRectangleOrigin/Size
  std::optional<PlusFan> fan;          // VolumeReconstruction Fan* attributes, when given
  std::vector<std::string> warnings;
};

// Reads CoordinateDefinitions/Transform From="Image" To="Probe" and the VolumeReconstruction
// clipping attributes. The error names the file and the element or attribute at fault.
Result<PlusCalibration> read_plus_calibration(const std::filesystem::path& xml_file);

}  // namespace echoslice::io
