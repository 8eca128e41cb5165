#pragma once
// Image geometry of a scan: how pixel (u, v) maps to a point on the scan's image plane, in
// metres. Column u, row v; row 0 is the first row of the bitmap (docs/formats.md).

#include <array>
#include <cstdint>
#include <variant>
#include <vector>

#include <glm/vec2.hpp>

namespace echoslice::io {

// The centre of pixel (u, v) lies at (origin[0] + (u + 0.5)·spacing[0],
// origin[1] + (v + 0.5)·spacing[1]); the image covers [origin, origin + size·spacing].
struct CartesianGeometry {
  std::array<double, 2> spacing_m{1.0, 1.0};
  std::array<double, 2> origin_m{0.0, 0.0};

  bool operator==(const CartesianGeometry&) const = default;
};

// Polar image: columns are beams, rows are range samples. Angle φ, range ρ map to the plane
// point (ρ·sin φ, ρ·cos φ): +y points away from the transducer, φ = 0 straight ahead.
// Column c has angle angle_start + (c + 0.5)/W·(angle_stop − angle_start), unless
// beam_angles_deg lists one angle per column (non-uniform beams).
struct FanGeometry {
  double angle_start_deg = -70.0;
  double angle_stop_deg = 70.0;
  std::vector<double> beam_angles_deg;  // empty: uniform beams between start and stop
  double range_start_m = 0.0;
  double range_stop_m = 100.0;

  bool operator==(const FanGeometry&) const = default;
};

using ScanGeometry = std::variant<CartesianGeometry, FanGeometry>;

const char* geometry_type_name(const ScanGeometry& geometry);  // "cartesian" or "fan"

// Angle of the centre of column `column` in a fan `width` beams wide.
double beam_angle_deg(const FanGeometry& fan, std::uint32_t width, double column);
// The angular interval the fan's beams cover (edges, not centres). For a per-beam list the
// outer edges lie half a neighbouring beam spacing beyond the outermost centres.
std::array<double, 2> fan_edge_angles_deg(const FanGeometry& fan);
// Range of the centre of row `row` in a fan `height` samples deep.
double sample_range_m(const FanGeometry& fan, std::uint32_t height, double row);

// Plane point (metres) of the centre of pixel (u, v) in an image of width × height.
glm::dvec2 pixel_centre_on_plane(const ScanGeometry& geometry, std::uint32_t width,
                                 std::uint32_t height, double u, double v);

}  // namespace echoslice::io
