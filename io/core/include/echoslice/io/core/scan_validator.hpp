#pragma once
// Validation of scans from any source, before they reach the store. Each problem has its
// own code and a message naming the field and the offending value.

#include <cstdint>
#include <string>
#include <vector>

#include "echoslice/io/core/scan.hpp"

namespace echoslice::io {

struct ValidationLimits {
  std::uint32_t max_width = 8192;   // scan.max_width
  std::uint32_t max_height = 8192;  // scan.max_height
  // Largest |RᵀR − I| element accepted for the pose's rotation part. Trackers and
  // calibrations carry small errors; scale or shear beyond this means the pose is not
  // "image metres → world metres".
  double orthonormal_tolerance = 1e-3;
};

enum class ScanProblemCode {
  NonFiniteTimestamp,
  NonFinitePose,
  PoseNotAffine,  // bottom row is not (0, 0, 0, 1)
  SingularPose,   // rotation part has (near) zero determinant
  PoseNotOrthonormal,
  ZeroDimension,
  OversizedDimension,
  UnsupportedPixelFormat,
  PayloadSizeMismatch,
  NonFinitePixel,  // f32 pixels that are nan or infinite
  InvalidCartesianGeometry,
  FanAngleOutOfRange,  // outside (−90°, 90°)
  FanAnglesNotMonotonic,
  BeamAngleCountMismatch,
  FanRangeInvalid,  // range stop ≤ start, negative or non-finite range
  ValidExtentOutsideImage,
  InvalidDbScale,  // metadata: a dB end that is not finite, or both ends equal
  InvalidBottomRange,  // not one bottom range per column, or one negative or infinite
};

const char* to_string(ScanProblemCode code);

struct ScanProblem {
  ScanProblemCode code;
  std::string field;    // the field as files name it: "pose", "geometry.range_stop_m", ...
  std::string message;  // e.g. "pose[3] is nan (must be finite)"
};

// Every problem of the scan; empty when the scan is valid.
std::vector<ScanProblem> validate_scan(const Scan& scan, const ValidationLimits& limits = {});

// Problems of the geometry alone, for an image `width` columns wide (a per-beam angle list
// must have one angle per column).
std::vector<ScanProblem> validate_geometry(const ScanGeometry& geometry, std::uint32_t width);

}  // namespace echoslice::io
