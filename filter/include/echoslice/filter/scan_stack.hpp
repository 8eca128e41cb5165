#pragma once
// Stacks of parallel, equally spaced scans filtered as one volume with StreamlineFilter3D.

#include <array>
#include <vector>

#include "echoslice/filter/streamline_filter_3d.hpp"
#include "echoslice/io/core/result.hpp"
#include "echoslice/io/core/scan.hpp"

namespace echoslice::filter {

enum class StackSpacing {
  kVoxels,    // the filter's steps and directions in voxels, whatever the slice spacing
  kPhysical,  // in metres, measured in units of the pixel width (spacing_m[0])
};

struct ScanStackOptions {
  StackSpacing spacing = StackSpacing::kVoxels;
  // Largest difference of any element of the pose's rotation part from the first scan's.
  double rotation_tolerance = 1e-6;
  // Largest position error (in-plane offset, deviation from equal steps), as a fraction of
  // the smaller pixel spacing.
  double position_tolerance_px = 0.01;
};

// What check_scan_stack found: the volume the stack forms.
struct ScanStackLayout {
  io::PixelRect rect;                 // the valid rectangle, common to all scans
  std::array<double, 3> spacing_m{};  // pixel width, pixel height, slice step (≥ 0)
  double signed_slice_step_m = 0.0;   // along the first scan's plane normal
};

// Checks that the scans (at least 2) form a stack: the same size, valid rectangle and
// Cartesian geometry, the same rotation within tolerance, and origins on the first scan's
// plane normal at equal non-zero steps in the order given. The error names the first scan
// that breaks it, and why.
io::Result<ScanStackLayout> check_scan_stack(const std::vector<io::Scan>& scans,
                                             const ScanStackOptions& options = {});

// Filters the stack's valid rectangles as one volume (scan i is slice z = i) and writes the
// result back into each scan's pixels in its own pixel format; nothing else changes. On an
// error (check_scan_stack's, or unusable parameters) the scans are untouched.
io::Status filter_scan_stack(std::vector<io::Scan>& scans, const StreamlineFilter3DParams& params,
                             const ScanStackOptions& options = {});

}  // namespace echoslice::filter
