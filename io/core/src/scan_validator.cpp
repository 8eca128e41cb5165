#include "echoslice/io/core/scan_validator.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

#include <fmt/format.h>
#include <glm/mat3x3.hpp>

namespace echoslice::io {

namespace {

constexpr double kSingularDeterminant = 1e-9;

void add(std::vector<ScanProblem>& problems, ScanProblemCode code, std::string field,
         std::string message) {
  problems.push_back({code, std::move(field), std::move(message)});
}

void check_pose(const glm::dmat4& pose, const ValidationLimits& limits,
                std::vector<ScanProblem>& problems) {
  std::string non_finite;
  for (int i = 0; i < 16; ++i) {
    const double value = pose_element(pose, i);
    if (!std::isfinite(value)) {
      non_finite += fmt::format("{}pose[{}] is {}", non_finite.empty() ? "" : ", ", i, value);
    }
  }
  if (!non_finite.empty()) {
    add(problems, ScanProblemCode::NonFinitePose, "pose", non_finite + " (must be finite)");
    return;  // the remaining checks are meaningless on nan
  }
  if (pose_element(pose, 12) != 0.0 || pose_element(pose, 13) != 0.0 ||
      pose_element(pose, 14) != 0.0 || pose_element(pose, 15) != 1.0) {
    add(problems, ScanProblemCode::PoseNotAffine, "pose",
        fmt::format("pose bottom row is [{}, {}, {}, {}] (must be [0, 0, 0, 1])",
                    pose_element(pose, 12), pose_element(pose, 13), pose_element(pose, 14),
                    pose_element(pose, 15)));
  }
  const glm::dmat3 rotation(pose);
  const double det = glm::determinant(rotation);
  if (std::abs(det) < kSingularDeterminant) {
    add(problems, ScanProblemCode::SingularPose, "pose",
        fmt::format("pose rotation part is singular (determinant {}; the upper-left 3×3 must "
                    "be a rotation)",
                    det));
    return;
  }
  const glm::dmat3 gram = glm::transpose(rotation) * rotation;
  double worst = 0.0;
  for (int c = 0; c < 3; ++c) {
    for (int r = 0; r < 3; ++r) {
      worst = std::max(worst, std::abs(gram[c][r] - (c == r ? 1.0 : 0.0)));
    }
  }
  if (worst > limits.orthonormal_tolerance) {
    add(problems, ScanProblemCode::PoseNotOrthonormal, "pose",
        fmt::format("pose rotation part is not orthonormal: max |RᵀR − I| = {:.3g} exceeds "
                    "the tolerance {} (pixel scale belongs in the geometry's spacing, not in "
                    "the pose)",
                    worst, limits.orthonormal_tolerance));
  }
}

void check_dimension(const char* name, std::uint32_t value, std::uint32_t limit,
                     const char* limit_key, std::vector<ScanProblem>& problems) {
  if (value == 0) {
    add(problems, ScanProblemCode::ZeroDimension, name,
        fmt::format("{} is 0 (must be at least 1)", name));
  } else if (value > limit) {
    add(problems, ScanProblemCode::OversizedDimension, name,
        fmt::format("{} {} exceeds the limit {} ({})", name, value, limit, limit_key));
  }
}

void check_fan_angle(const std::string& field, double angle_deg,
                     std::vector<ScanProblem>& problems) {
  if (!(angle_deg > -90.0 && angle_deg < 90.0)) {
    add(problems, ScanProblemCode::FanAngleOutOfRange, field,
        fmt::format("{} is {} (must lie in (-90, 90) degrees)", field, angle_deg));
  }
}

void check_cartesian(const CartesianGeometry& g, std::vector<ScanProblem>& problems) {
  for (int i = 0; i < 2; ++i) {
    if (!(std::isfinite(g.spacing_m[i]) && g.spacing_m[i] > 0.0)) {
      add(problems, ScanProblemCode::InvalidCartesianGeometry, "geometry.spacing",
          fmt::format("geometry.spacing[{}] is {} (must be finite and > 0 metres)", i,
                      g.spacing_m[i]));
    }
    if (!std::isfinite(g.origin_m[i])) {
      add(problems, ScanProblemCode::InvalidCartesianGeometry, "geometry.origin",
          fmt::format("geometry.origin[{}] is {} (must be finite)", i, g.origin_m[i]));
    }
  }
}

void check_fan(const FanGeometry& g, std::uint32_t width, std::vector<ScanProblem>& problems) {
  if (g.beam_angles_deg.empty()) {
    check_fan_angle("geometry.angle_start_deg", g.angle_start_deg, problems);
    check_fan_angle("geometry.angle_stop_deg", g.angle_stop_deg, problems);
    if (g.angle_start_deg >= g.angle_stop_deg) {
      add(problems, ScanProblemCode::FanAnglesNotMonotonic, "geometry.angle_stop_deg",
          fmt::format("geometry.angle_stop_deg {} is not greater than angle_start_deg {} "
                      "(beams run from start to stop in increasing angle)",
                      g.angle_stop_deg, g.angle_start_deg));
    }
  } else {
    const auto& a = g.beam_angles_deg;
    for (std::size_t i = 0; i < a.size(); ++i) {
      check_fan_angle(fmt::format("geometry.beam_angles_deg[{}]", i), a[i], problems);
    }
    for (std::size_t i = 1; i < a.size(); ++i) {
      if (!(a[i] > a[i - 1])) {
        add(problems, ScanProblemCode::FanAnglesNotMonotonic, "geometry.beam_angles_deg",
            fmt::format("geometry.beam_angles_deg[{}] = {} is not greater than [{}] = {} "
                        "(beam angles must increase strictly)",
                        i, a[i], i - 1, a[i - 1]));
        break;
      }
    }
    if (width != 0 && a.size() != width) {
      add(problems, ScanProblemCode::BeamAngleCountMismatch, "geometry.beam_angles_deg",
          fmt::format("geometry.beam_angles_deg lists {} beams but the image is {} columns "
                      "wide (one angle per column)",
                      a.size(), width));
    }
  }
  if (!std::isfinite(g.range_start_m) || g.range_start_m < 0.0) {
    add(problems, ScanProblemCode::FanRangeInvalid, "geometry.range_start_m",
        fmt::format("geometry.range_start_m is {} (must be finite and ≥ 0 metres)",
                    g.range_start_m));
  } else if (!std::isfinite(g.range_stop_m) || !(g.range_stop_m > g.range_start_m)) {
    add(problems, ScanProblemCode::FanRangeInvalid, "geometry.range_stop_m",
        fmt::format("geometry.range_stop_m {} is not greater than range_start_m {} "
                    "(must be finite and beyond the start)",
                    g.range_stop_m, g.range_start_m));
  }
}

void check_f32_pixels(const Scan& scan, std::vector<ScanProblem>& problems) {
  std::size_t bad = 0;
  std::size_t first = 0;
  float first_value = 0.0f;
  const std::size_t count = scan.pixels.size() / 4;
  for (std::size_t i = 0; i < count; ++i) {
    float value;
    std::memcpy(&value, scan.pixels.data() + 4 * i, 4);
    if (!std::isfinite(value)) {
      if (bad++ == 0) {
        first = i;
        first_value = value;
      }
    }
  }
  if (bad > 0) {
    add(problems, ScanProblemCode::NonFinitePixel, "pixels",
        fmt::format("pixels: {} f32 values are not finite, the first at (u, v) = ({}, {}): {} "
                    "(intensities must be finite)",
                    bad, first % scan.width, first / scan.width, static_cast<double>(first_value)));
  }
}

}  // namespace

const char* to_string(ScanProblemCode code) {
  switch (code) {
    case ScanProblemCode::NonFiniteTimestamp:
      return "non_finite_timestamp";
    case ScanProblemCode::NonFinitePose:
      return "non_finite_pose";
    case ScanProblemCode::PoseNotAffine:
      return "pose_not_affine";
    case ScanProblemCode::SingularPose:
      return "singular_pose";
    case ScanProblemCode::PoseNotOrthonormal:
      return "pose_not_orthonormal";
    case ScanProblemCode::ZeroDimension:
      return "zero_dimension";
    case ScanProblemCode::OversizedDimension:
      return "oversized_dimension";
    case ScanProblemCode::UnsupportedPixelFormat:
      return "unsupported_pixel_format";
    case ScanProblemCode::PayloadSizeMismatch:
      return "payload_size_mismatch";
    case ScanProblemCode::NonFinitePixel:
      return "non_finite_pixel";
    case ScanProblemCode::InvalidCartesianGeometry:
      return "invalid_cartesian_geometry";
    case ScanProblemCode::FanAngleOutOfRange:
      return "fan_angle_out_of_range";
    case ScanProblemCode::FanAnglesNotMonotonic:
      return "fan_angles_not_monotonic";
    case ScanProblemCode::BeamAngleCountMismatch:
      return "beam_angle_count_mismatch";
    case ScanProblemCode::FanRangeInvalid:
      return "fan_range_invalid";
    case ScanProblemCode::ValidExtentOutsideImage:
      return "valid_extent_outside_image";
    case ScanProblemCode::InvalidDbScale:
      return "invalid_db_scale";
    case ScanProblemCode::InvalidBottomRange:
      return "invalid_bottom_range";
  }
  return "unknown";
}

std::vector<ScanProblem> validate_geometry(const ScanGeometry& geometry, std::uint32_t width) {
  std::vector<ScanProblem> problems;
  if (const auto* cartesian = std::get_if<CartesianGeometry>(&geometry)) {
    check_cartesian(*cartesian, problems);
  } else {
    check_fan(std::get<FanGeometry>(geometry), width, problems);
  }
  return problems;
}

std::vector<ScanProblem> validate_scan(const Scan& scan, const ValidationLimits& limits) {
  std::vector<ScanProblem> problems;
  if (!std::isfinite(scan.timestamp_s)) {
    add(problems, ScanProblemCode::NonFiniteTimestamp, "timestamp",
        fmt::format("timestamp is {} (must be finite seconds)", scan.timestamp_s));
  }
  check_pose(scan.pose, limits, problems);
  check_dimension("width", scan.width, limits.max_width, "scan.max_width", problems);
  check_dimension("height", scan.height, limits.max_height, "scan.max_height", problems);
  const bool dimensions_ok = scan.width > 0 && scan.height > 0 && scan.width <= limits.max_width &&
                             scan.height <= limits.max_height;

  if (!is_supported(scan.pixel_format)) {
    add(problems, ScanProblemCode::UnsupportedPixelFormat, "pixel_format",
        fmt::format("pixel format code {} is not supported (u8 = 1, u16 = 2, f32 = 3)",
                    static_cast<int>(scan.pixel_format)));
  } else if (dimensions_ok) {
    const std::size_t expected =
        static_cast<std::size_t>(scan.width) * scan.height * bytes_per_pixel(scan.pixel_format);
    if (scan.pixels.size() != expected) {
      add(problems, ScanProblemCode::PayloadSizeMismatch, "pixels",
          fmt::format("pixel payload is {} bytes but {}×{} {} needs {}", scan.pixels.size(),
                      scan.width, scan.height, to_string(scan.pixel_format), expected));
    } else if (scan.pixel_format == PixelFormat::F32) {
      check_f32_pixels(scan, problems);
    }
  }

  auto geometry_problems = validate_geometry(scan.geometry, scan.width);
  problems.insert(problems.end(), std::make_move_iterator(geometry_problems.begin()),
                  std::make_move_iterator(geometry_problems.end()));

  if (scan.valid_extent) {
    const PixelRect& r = *scan.valid_extent;
    if (r.width == 0 || r.height == 0) {
      add(problems, ScanProblemCode::ValidExtentOutsideImage, "valid_extent",
          fmt::format("valid_extent is empty ({}×{} pixels)", r.width, r.height));
    } else if (std::uint64_t{r.x} + r.width > scan.width ||
               std::uint64_t{r.y} + r.height > scan.height) {
      add(problems, ScanProblemCode::ValidExtentOutsideImage, "valid_extent",
          fmt::format("valid_extent x {} + width {}, y {} + height {} exceeds the {}×{} image", r.x,
                      r.width, r.y, r.height, scan.width, scan.height));
    }
  }
  if (const std::optional<DbScale>& db = scan.metadata.db) {
    if (!std::isfinite(db->at_zero_db) || !std::isfinite(db->at_one_db) ||
        db->at_zero_db == db->at_one_db) {
      add(problems, ScanProblemCode::InvalidDbScale, "metadata.db_range",
          fmt::format("metadata.db_range is [{}, {}] (must be two finite, different dB values: "
                      "those of intensity 0 and 1)",
                      db->at_zero_db, db->at_one_db));
    }
  }
  const std::vector<float>& bottom = scan.bottom_range_m;
  if (!bottom.empty() && bottom.size() != scan.width) {
    add(problems, ScanProblemCode::InvalidBottomRange, "bottom_range_m",
        fmt::format("bottom_range_m has {} ranges for {} columns (must be one per column)",
                    bottom.size(), scan.width));
  } else {
    for (std::size_t c = 0; c < bottom.size(); ++c) {
      if (std::isnan(bottom[c]) || (std::isfinite(bottom[c]) && bottom[c] >= 0.0f)) continue;
      add(problems, ScanProblemCode::InvalidBottomRange, "bottom_range_m",
          fmt::format("bottom_range_m[{}] is {} m (must be a range ≥ 0, or nan for no "
                      "detection)",
                      c, bottom[c]));
      break;  // one line for the scan, not one per beam
    }
  }
  return problems;
}

}  // namespace echoslice::io
