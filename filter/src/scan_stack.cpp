#include "echoslice/filter/scan_stack.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include <fmt/format.h>
#include <glm/geometric.hpp>

#include "echoslice/filter/float_image.hpp"

namespace echoslice::filter {

namespace {

std::string scan_name(const std::vector<io::Scan>& scans, std::size_t i) {
  return fmt::format("scan {} (sequence {})", i, scans[i].sequence);
}

glm::dvec3 column(const glm::dmat4& pose, int c) { return glm::dvec3(pose[c]); }

}  // namespace

io::Result<ScanStackLayout> check_scan_stack(const std::vector<io::Scan>& scans,
                                             const ScanStackOptions& options) {
  if (scans.size() < 2) {
    return io::Error{
        fmt::format("scan stack of {} scans (must hold at least 2 parallel scans)", scans.size())};
  }
  const io::Scan& first = scans[0];
  const auto* geometry = std::get_if<io::CartesianGeometry>(&first.geometry);
  if (geometry == nullptr) {
    return io::Error{fmt::format("{}: {} geometry (a scan stack must be cartesian)",
                                 scan_name(scans, 0), io::geometry_type_name(first.geometry))};
  }
  ScanStackLayout layout;
  layout.rect = first.valid_rect();
  const glm::dvec3 normal =
      glm::normalize(glm::cross(column(first.pose, 0), column(first.pose, 1)));
  if (!std::isfinite(normal.x) || !std::isfinite(normal.y) || !std::isfinite(normal.z)) {
    return io::Error{
        fmt::format("{}: pose has no plane normal (its first two columns are "
                    "parallel or zero)",
                    scan_name(scans, 0))};
  }
  const double tolerance_m =
      options.position_tolerance_px * std::min(geometry->spacing_m[0], geometry->spacing_m[1]);
  const glm::dvec3 origin = column(first.pose, 3);
  double step_m = 0.0;
  for (std::size_t i = 0; i < scans.size(); ++i) {
    const io::Scan& scan = scans[i];
    if (scan.pixels.size() !=
        std::size_t{scan.width} * scan.height * io::bytes_per_pixel(scan.pixel_format)) {
      return io::Error{fmt::format(
          "{}: {} bytes of pixels for {} × {} {} (must be {})", scan_name(scans, i),
          scan.pixels.size(), scan.width, scan.height, io::to_string(scan.pixel_format),
          std::size_t{scan.width} * scan.height * io::bytes_per_pixel(scan.pixel_format))};
    }
    if (i == 0) continue;
    if (scan.width != first.width || scan.height != first.height) {
      return io::Error{fmt::format("{}: {} × {} pixels (the stack's first scan has {} × {})",
                                   scan_name(scans, i), scan.width, scan.height, first.width,
                                   first.height)};
    }
    if (scan.geometry != first.geometry) {
      return io::Error{
          fmt::format("{}: geometry differs from scan 0's (a stack's scans share one "
                      "cartesian spacing and origin)",
                      scan_name(scans, i))};
    }
    if (scan.valid_rect() != layout.rect) {
      return io::Error{fmt::format("{}: valid extent differs from scan 0's", scan_name(scans, i))};
    }
    double rotation_difference = 0.0;
    for (int c = 0; c < 3; ++c) {
      for (int r = 0; r < 3; ++r) {
        rotation_difference =
            std::max(rotation_difference, std::abs(scan.pose[c][r] - first.pose[c][r]));
      }
    }
    if (!(rotation_difference <= options.rotation_tolerance)) {
      return io::Error{fmt::format(
          "{}: not parallel to scan 0: its pose's rotation differs by {:.3g} in an element "
          "(must be within {:.3g})",
          scan_name(scans, i), rotation_difference, options.rotation_tolerance)};
    }
    const glm::dvec3 offset = column(scan.pose, 3) - origin;
    const double along = glm::dot(offset, normal);
    const double across = glm::length(offset - along * normal);
    if (!(across <= tolerance_m)) {
      return io::Error{fmt::format(
          "{}: origin lies {:.3g} m off scan 0's plane normal (must be within {:.3g} m: "
          "a stack's scans differ only by a translation along the normal)",
          scan_name(scans, i), across, tolerance_m)};
    }
    if (i == 1) {
      step_m = along;
      if (!(std::abs(step_m) > tolerance_m)) {
        return io::Error{fmt::format(
            "{}: {:.3g} m from scan 0 along the normal (slices must be more than {:.3g} m apart)",
            scan_name(scans, i), step_m, tolerance_m)};
      }
      continue;
    }
    const double expected = static_cast<double>(i) * step_m;
    if (!(std::abs(along - expected) <= tolerance_m)) {
      return io::Error{fmt::format(
          "{}: {:.6g} m from scan 0 along the normal, expected {:.6g} m for equal steps of "
          "{:.6g} m (must be within {:.3g} m)",
          scan_name(scans, i), along, expected, step_m, tolerance_m)};
    }
  }
  layout.spacing_m = {geometry->spacing_m[0], geometry->spacing_m[1], std::abs(step_m)};
  layout.signed_slice_step_m = step_m;
  return layout;
}

io::Status filter_scan_stack(std::vector<io::Scan>& scans, const StreamlineFilter3DParams& params,
                             const ScanStackOptions& options) {
  io::Result<ScanStackLayout> layout = check_scan_stack(scans, options);
  if (!layout.ok()) return layout.error();
  const io::PixelRect rect = layout->rect;
  StreamlineFilter3DParams volume_params = params;
  if (options.spacing == StackSpacing::kPhysical) {
    // In units of the pixel width, so that the step keeps its meaning in pixels along x.
    const double unit = layout->spacing_m[0];
    volume_params.spacing = {1.0, layout->spacing_m[1] / unit, layout->spacing_m[2] / unit};
  }
  if (io::Status valid = validate(volume_params); !valid.ok()) return valid;
  if (rect.width == 0 || rect.height == 0) return io::Success{};

  const auto depth = static_cast<std::uint32_t>(scans.size());
  FloatVolume volume(rect.width, rect.height, depth);
  for (std::uint32_t z = 0; z < depth; ++z) {
    const FloatImage slice = intensities(scans[z], rect);
    std::copy(slice.values.begin(), slice.values.end(),
              volume.values.begin() + static_cast<std::ptrdiff_t>(volume.index(0, 0, z)));
  }
  const FloatVolume filtered = StreamlineFilter3D(volume_params).apply(volume);
  FloatImage slice(rect.width, rect.height);
  for (std::uint32_t z = 0; z < depth; ++z) {
    const auto begin = filtered.values.begin() + static_cast<std::ptrdiff_t>(volume.index(0, 0, z));
    std::copy(begin, begin + static_cast<std::ptrdiff_t>(slice.values.size()),
              slice.values.begin());
    store_intensities(slice, rect, scans[z]);
  }
  return io::Success{};
}

}  // namespace echoslice::filter
