#include "echoslice/io/core/scan_geometry.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "echoslice/io/core/assert.hpp"

namespace echoslice::io {

namespace {
template <class... Ts>
struct Overloaded : Ts... {
  using Ts::operator()...;
};
// Spelled out for clang 14 (the fuzzers' compiler), which does not deduce aggregates' arguments.
template <class... Ts>
Overloaded(Ts...) -> Overloaded<Ts...>;
}  // namespace

const char* geometry_type_name(const ScanGeometry& geometry) {
  return std::holds_alternative<CartesianGeometry>(geometry) ? "cartesian" : "fan";
}

double beam_angle_deg(const FanGeometry& fan, std::uint32_t width, double column) {
  ECHOSLICE_ASSERT(width > 0, "a fan needs at least one beam");
  if (!fan.beam_angles_deg.empty()) {
    ECHOSLICE_ASSERT(fan.beam_angles_deg.size() == width, "beam list must match the width");
    // Between listed centres the angle is interpolated linearly; beyond them it is
    // extrapolated with the outermost spacing.
    const auto& a = fan.beam_angles_deg;
    if (a.size() == 1) return a[0];
    const double last = static_cast<double>(a.size() - 1);
    const double c = std::clamp(column, 0.0, last);
    const auto i = static_cast<std::size_t>(std::min(std::floor(c), last - 1.0));
    const double t = column - static_cast<double>(i);
    return a[i] + t * (a[i + 1] - a[i]);
  }
  return fan.angle_start_deg + (column + 0.5) / width * (fan.angle_stop_deg - fan.angle_start_deg);
}

std::array<double, 2> fan_edge_angles_deg(const FanGeometry& fan) {
  if (fan.beam_angles_deg.empty()) return {fan.angle_start_deg, fan.angle_stop_deg};
  const auto& a = fan.beam_angles_deg;
  if (a.size() == 1) return {a[0], a[0]};
  const std::size_t n = a.size();
  return {a[0] - 0.5 * (a[1] - a[0]), a[n - 1] + 0.5 * (a[n - 1] - a[n - 2])};
}

double sample_range_m(const FanGeometry& fan, std::uint32_t height, double row) {
  ECHOSLICE_ASSERT(height > 0, "a fan needs at least one range sample");
  return fan.range_start_m + (row + 0.5) / height * (fan.range_stop_m - fan.range_start_m);
}

glm::dvec2 pixel_centre_on_plane(const ScanGeometry& geometry, std::uint32_t width,
                                 std::uint32_t height, double u, double v) {
  return std::visit(Overloaded{
                        [&](const CartesianGeometry& g) {
                          return glm::dvec2(g.origin_m[0] + (u + 0.5) * g.spacing_m[0],
                                            g.origin_m[1] + (v + 0.5) * g.spacing_m[1]);
                        },
                        [&](const FanGeometry& g) {
                          const double phi = beam_angle_deg(g, width, u) * std::numbers::pi / 180.0;
                          const double rho = sample_range_m(g, height, v);
                          return glm::dvec2(rho * std::sin(phi), rho * std::cos(phi));
                        },
                    },
                    geometry);
}

}  // namespace echoslice::io
