// Where a KMALL ping was taken: #SPO fixes on the local tangent plane, interpolated or dead
// reckoned; #SKM attitude interpolated; the #IIP lever arm to the receiving transducer.

#include "kmall_navigation.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "echoslice/io/recordings/kmall_reader.hpp"

namespace echoslice::io {

namespace {

constexpr double kDeg = M_PI / 180.0;

double lerp(double a, double b, double t) { return a + (b - a) * t; }

}  // namespace

namespace detail {

glm::dmat3 vessel_to_ned(double roll_deg, double pitch_deg, double heading_deg) {
  const double r = roll_deg * kDeg, p = pitch_deg * kDeg, h = heading_deg * kDeg;
  // GLM is column-major: each glm::dmat3(...) below lists columns.
  const glm::dmat3 rz(std::cos(h), std::sin(h), 0, -std::sin(h), std::cos(h), 0, 0, 0, 1);
  const glm::dmat3 ry(std::cos(p), 0, -std::sin(p), 0, 1, 0, std::sin(p), 0, std::cos(p));
  const glm::dmat3 rx(1, 0, 0, 0, std::cos(r), std::sin(r), 0, -std::sin(r), std::cos(r));
  return rz * ry * rx;
}

}  // namespace detail

glm::dvec2 KmallReader::east_north_m(double latitude_deg, double longitude_deg) const {
  // WGS84 radii of curvature at the origin: meridian M and prime vertical N.
  constexpr double kA = 6378137.0;
  constexpr double kF = 1.0 / 298.257223563;
  constexpr double kE2 = kF * (2.0 - kF);
  const double s = std::sin(origin_lat_deg_ * kDeg);
  const double w = std::sqrt(1.0 - kE2 * s * s);
  const double m = kA * (1.0 - kE2) / (w * w * w);
  const double n = kA / w;
  double dlon = longitude_deg - origin_lon_deg_;
  if (dlon > 180.0) dlon -= 360.0;
  if (dlon < -180.0) dlon += 360.0;
  return {dlon * kDeg * n * std::cos(origin_lat_deg_ * kDeg),
          (latitude_deg - origin_lat_deg_) * kDeg * m};
}

Result<KmallNavigation> KmallReader::navigation(const KmallPing& ping) const {
  KmallNavigation nav;
  const double t = ping.time_s;
  // Position: linear between the fixes around t; beyond them, dead reckoning from the nearest
  // fix with its speed and course over ground (held when those are unavailable).
  glm::dvec2 en(0.0);
  if (!positions_.empty()) {
    auto after =
        std::lower_bound(positions_.begin(), positions_.end(), t,
                         [](const KmallPosition& p, double time) { return p.time_s < time; });
    if (after != positions_.begin() && after != positions_.end()) {
      const auto i = static_cast<std::size_t>(after - positions_.begin());
      const double f =
          (t - positions_[i - 1].time_s) / (positions_[i].time_s - positions_[i - 1].time_s);
      en = positions_en_m_[i - 1] + (positions_en_m_[i] - positions_en_m_[i - 1]) * f;
    } else {
      const std::size_t i = after == positions_.end() ? positions_.size() - 1 : 0;
      const KmallPosition& p = positions_[i];
      const double dt = t - p.time_s;
      en = positions_en_m_[i];
      if (p.speed_m_s >= 0.0 && p.course_deg >= 0.0) {
        en += glm::dvec2(std::sin(p.course_deg * kDeg), std::cos(p.course_deg * kDeg)) *
              (p.speed_m_s * dt);
      }
      nav.position_extrapolated_s = std::abs(dt);
    }
  }
  // Attitude: linear between samples (heading along the shorter way round), held beyond them.
  if (!attitudes_.empty()) {
    auto after =
        std::lower_bound(attitudes_.begin(), attitudes_.end(), t,
                         [](const KmallAttitude& a, double time) { return a.time_s < time; });
    if (after == attitudes_.begin() || after == attitudes_.end()) {
      const KmallAttitude& a = after == attitudes_.end() ? attitudes_.back() : attitudes_.front();
      nav.roll_deg = a.roll_deg;
      nav.pitch_deg = a.pitch_deg;
      nav.heading_deg = a.heading_deg;
      nav.heave_m = a.heave_m;
    } else {
      const KmallAttitude& a = *(after - 1);
      const KmallAttitude& b = *after;
      const double f = (t - a.time_s) / (b.time_s - a.time_s);
      nav.roll_deg = lerp(a.roll_deg, b.roll_deg, f);
      nav.pitch_deg = lerp(a.pitch_deg, b.pitch_deg, f);
      double turn = std::remainder(b.heading_deg - a.heading_deg, 360.0);
      nav.heading_deg = std::fmod(a.heading_deg + turn * f + 360.0, 360.0);
      nav.heave_m = lerp(a.heave_m, b.heave_m, f);
    }
  } else {
    nav.heave_m = ping.heave_m;
  }
  // The reference point sits water_line_z above the water line (world z = 0), heave down.
  nav.reference_enu_m = {en.x, en.y, installation_.water_line_z_m - nav.heave_m};
  glm::dvec3 lever(0.0);
  const std::string index = std::to_string(ping.rx_transducer_index + 1);
  for (const std::string& name : {"TRAI_RX" + index, "TRAI_HD" + index}) {
    if (auto it = installation_.transducers_m.find(name); it != installation_.transducers_m.end()) {
      lever = it->second;
      break;
    }
  }
  nav.transducer_enu_m =
      nav.reference_enu_m +
      detail::ned_to_enu(detail::vessel_to_ned(nav.roll_deg, nav.pitch_deg, nav.heading_deg) *
                         lever);
  return nav;
}

}  // namespace echoslice::io
