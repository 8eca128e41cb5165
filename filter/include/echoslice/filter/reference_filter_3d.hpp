#pragma once
// The plain per-voxel implementation of the 3D filter (docs/filtering.md, "The 3D variant").

#include "echoslice/filter/streamline_filter_3d.hpp"

namespace echoslice::filter {

// The plain per-voxel implementation, written for clarity: sample positions from scratch,
// clamped trilinear sampling, two-pass variance and the RK4 walk in double, one thread. It
// defines what StreamlineFilter3D computes; the tests compare them.
DirectionField3D reference_directions_3d(const FloatVolume& volume,
                                         const StreamlineFilter3DParams& params);
FloatVolume reference_streamline_filter_3d(const FloatVolume& volume,
                                           const StreamlineFilter3DParams& params);

}  // namespace echoslice::filter
