#include "echoslice/reconstruction/seabed.hpp"

#include <cmath>
#include <numbers>
#include <variant>

namespace echoslice::reconstruction {

bool has_seabed(const io::Scan& scan, const Seabed& rule) {
  if (rule.mode == Seabed::Mode::Off) return false;
  const io::Modality modality = scan.metadata.modality;
  return std::holds_alternative<io::FanGeometry>(scan.geometry) &&
         (modality == io::Modality::Sonar || modality == io::Modality::Unknown);
}

namespace {

// Columns without a bottom between or beyond columns with one (a beam whose echo the swath
// rule or the range's end cut short) take the seabed at the depth of their neighbours: in a
// fan, the plane's y (down for a fan hanging vertically) interpolated between the nearest
// columns with a bottom on either side, or the nearest one's beyond the last, at this beam's
// angle (ρ = y / cos φ); in a cartesian image, the row itself. A beam at ±84° or more is left.
void fill_missing_columns(const io::Scan& scan, std::vector<float>& rows) {
  const auto* fan = std::get_if<io::FanGeometry>(&scan.geometry);
  const std::size_t n = rows.size();
  std::vector<double> depth(n, std::nan(""));
  std::vector<double> cosine(n, 1.0);
  for (std::size_t c = 0; c < n; ++c) {
    if (fan) {
      cosine[c] = std::cos(io::beam_angle_deg(*fan, scan.width, static_cast<double>(c)) *
                           std::numbers::pi / 180.0);
    }
    if (std::isfinite(rows[c])) depth[c] = range_of_row(scan, rows[c]) * cosine[c];
  }
  std::vector<std::size_t> picked;
  for (std::size_t c = 0; c < n; ++c) {
    if (!std::isnan(depth[c])) picked.push_back(c);
  }
  if (picked.size() < 2) return;
  std::size_t next = 0;  // the first picked column at or after c
  for (std::size_t c = 0; c < n; ++c) {
    while (next < picked.size() && picked[next] < c) ++next;
    if (!std::isnan(depth[c]) || cosine[c] < 0.1) continue;
    double y;
    if (next == 0) {
      y = depth[picked.front()];
    } else if (next == picked.size()) {
      y = depth[picked.back()];
    } else {
      const std::size_t a = picked[next - 1], b = picked[next];
      const double t = static_cast<double>(c - a) / static_cast<double>(b - a);
      y = depth[a] + t * (depth[b] - depth[a]);
    }
    // Beyond the picks the bottom may rise: a filled column's seabed starts higher.
    rows[c] = static_cast<float>(row_of_range(scan, (y - kFilledColumnMargin_m) / cosine[c]));
  }
}

}  // namespace

SeabedRows seabed_rows(const io::Scan& scan, const io::PixelRect& valid, const Seabed& rule) {
  SeabedRows out;
  if (!has_seabed(scan, rule)) return out;
  const std::vector<BottomEcho> echoes = bottom_echoes(scan, valid, rule.detection);
  out.from_sounder = scan.bottom_range_m.size() == scan.width;
  out.seabed_rows.assign(scan.width, kNoSeabedRow);
  out.bottom_rows.assign(scan.width, std::numeric_limits<float>::quiet_NaN());
  for (std::uint32_t c = 0; c < scan.width; ++c) {
    const BottomEcho& echo = echoes[c];
    if (std::isnan(echo.range_m)) continue;
    out.bottom_rows[c] = static_cast<float>(row_of_range(scan, echo.range_m));
    const double top = std::isnan(echo.top_range_m) ? echo.range_m : echo.top_range_m;
    out.seabed_rows[c] = static_cast<float>(row_of_range(scan, top - rule.back_step_m));
  }
  fill_missing_columns(scan, out.seabed_rows);
  return out;
}

}  // namespace echoslice::reconstruction
