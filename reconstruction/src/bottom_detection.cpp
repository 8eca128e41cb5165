#include "echoslice/reconstruction/bottom_detection.hpp"

#include <algorithm>
#include <cmath>
#include <optional>
#include <variant>

#include "echoslice/io/core/assert.hpp"

namespace echoslice::reconstruction {

namespace {

// Row coordinate p ↔ range: a fan's ρ = start + p / h · (stop − start); a cartesian plane's
// y = origin + p · spacing (pixel centres at p = v + ½ in both, io/core/scan_geometry.hpp).
struct RowScale {
  double origin_m;
  double metres_per_row;
};

RowScale row_scale(const io::Scan& scan) {
  if (const auto* fan = std::get_if<io::FanGeometry>(&scan.geometry)) {
    ECHOSLICE_ASSERT(scan.height > 0, "a fan needs rows");
    return {fan->range_start_m, (fan->range_stop_m - fan->range_start_m) / scan.height};
  }
  const auto& g = std::get<io::CartesianGeometry>(scan.geometry);
  return {g.origin_m[1], g.spacing_m[1]};
}

// One beam's levels in dB, rows [first, first + size).
class BeamLevels {
 public:
  BeamLevels(const io::Scan& scan, std::uint32_t column, std::uint32_t first, std::uint32_t size)
      : first_(first), levels_(size), smoothed_(size) {
    for (std::uint32_t i = 0; i < size; ++i) levels_[i] = level_db(scan, column, first + i);
  }

  // The running mean over `rows` (centred; fewer at the ends).
  void smooth(std::uint32_t rows) {
    const std::size_t n = levels_.size();
    std::vector<double> prefix(n + 1, 0.0);
    for (std::size_t i = 0; i < n; ++i) prefix[i + 1] = prefix[i] + levels_[i];
    const std::size_t half = rows / 2;
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t lo = i >= half ? i - half : 0;
      const std::size_t hi = std::min(n, i + half + 1);
      smoothed_[i] = (prefix[hi] - prefix[lo]) / static_cast<double>(hi - lo);
    }
  }

  std::size_t size() const { return levels_.size(); }
  double level(std::size_t i) const { return levels_[i]; }
  double smoothed(std::size_t i) const { return smoothed_[i]; }
  std::size_t peak(std::size_t lo, std::size_t hi) const {
    return static_cast<std::size_t>(
        std::max_element(smoothed_.begin() + lo, smoothed_.begin() + hi) - smoothed_.begin());
  }
  double median() const {
    std::vector<double> sorted = levels_;
    std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
    return sorted[sorted.size() / 2];
  }
  // Row coordinate of index i's centre.
  double row(double i) const { return first_ + i + 0.5; }

 private:
  std::uint32_t first_;
  std::vector<double> levels_;
  std::vector<double> smoothed_;
};

// The echo around the smoothed peak `peak`, not reaching above index `from`: its power
// centroid and its top as rows, and its window's first and last index.
struct EchoRows {
  double centroid;
  double top;
  std::size_t first;
  std::size_t last;
  double peak_db;  // smoothed
};

EchoRows echo_around(const BeamLevels& beam, std::size_t peak, double window_db,
                     std::size_t from = 0) {
  const double floor_db = beam.smoothed(peak) - window_db;
  std::size_t a = peak, b = peak;
  while (a > from && beam.smoothed(a - 1) >= floor_db) --a;
  while (b + 1 < beam.size() && beam.smoothed(b + 1) >= floor_db) ++b;
  // Powers relative to the peak's, so 10^(L/10) stays in range whatever the dB scale.
  double weight_sum = 0.0, weighted_rows = 0.0;
  for (std::size_t i = a; i <= b; ++i) {
    const double weight = std::pow(10.0, (beam.level(i) - beam.smoothed(peak)) / 10.0);
    weight_sum += weight;
    weighted_rows += weight * beam.row(static_cast<double>(i));
  }
  // The first row of the window at the echo's level, and any just above it at that level
  // (the smoothing reaches half its rows beyond the echo both ways).
  std::size_t top = a;
  while (top < b && beam.level(top) < floor_db) ++top;
  while (top > from && beam.level(top - 1) >= floor_db) --top;
  return {weighted_rows / weight_sum, beam.row(static_cast<double>(top)) - 0.5, a, b,
          beam.smoothed(peak)};
}

// The rows of `valid` a beam is searched over: beyond min_range_m.
std::uint32_t first_searched_row(const io::Scan& scan, const io::PixelRect& valid,
                                 const BottomDetection& rule) {
  const double row = std::ceil(row_of_range(scan, rule.min_range_m) - 0.5);
  return std::max<std::uint32_t>(
      valid.y, static_cast<std::uint32_t>(std::clamp(row, 0.0, static_cast<double>(scan.height))));
}

std::vector<BottomEcho> find(const io::Scan& scan, const io::PixelRect& valid,
                             const BottomDetection& rule, bool sounders_picks) {
  std::vector<BottomEcho> echoes(scan.width);
  std::vector<double> peak_db(scan.width, std::nan(""));  // own picks' smoothed peaks
  const std::uint32_t first = first_searched_row(scan, valid, rule);
  const std::uint32_t end = valid.y + valid.height;
  if (first + 2 > end) return echoes;
  for (std::uint32_t column = valid.x; column < valid.x + valid.width; ++column) {
    BeamLevels beam(scan, column, first, end - first);
    beam.smooth(std::max<std::uint32_t>(rule.smoothing_rows, 1));
    BottomEcho& echo = echoes[column];
    if (sounders_picks) {
      const float pick = scan.bottom_range_m[column];
      if (std::isnan(pick)) continue;
      echo.range_m = pick;
      const double at = row_of_range(scan, pick) - 0.5 - first;  // index of the picked row
      const double reach = rule.smoothing_rows;
      const double last = static_cast<double>(beam.size()) - 1.0;
      if (at < -reach || at > last + reach) continue;  // outside the valid rows
      const double lo = std::clamp(std::floor(at - reach), 0.0, last);
      const double hi = std::clamp(std::ceil(at + reach), 0.0, last);
      const std::size_t peak =
          beam.peak(static_cast<std::size_t>(lo), static_cast<std::size_t>(hi) + 1);
      echo.top_range_m = static_cast<float>(range_of_row(
          scan,
          std::min(echo_around(beam, peak, rule.echo_window_db).top, row_of_range(scan, pick))));
      continue;
    }
    // An echo that reaches back to the first searched row is the transducer's ringing (or
    // the tail of one nearer): the search resumes beyond it.
    std::size_t from = 0;
    std::optional<EchoRows> rows;
    const double median = beam.median();
    while (from + 1 < beam.size()) {
      const std::size_t peak = beam.peak(from, beam.size());
      if (beam.smoothed(peak) < median + rule.margin_db) break;
      const EchoRows candidate = echo_around(beam, peak, rule.echo_window_db, from);
      if (candidate.first > from) {
        rows = candidate;
        break;
      }
      from = candidate.last + 1;
    }
    if (!rows) continue;
    echo.range_m = static_cast<float>(range_of_row(scan, rows->centroid));
    echo.top_range_m = static_cast<float>(range_of_row(scan, rows->top));
    peak_db[column] = rows->peak_db;
  }
  // The seabed is the strongest echo across the swath; a pick far weaker than most is a
  // school or a side lobe in a beam that does not reach the bottom.
  std::vector<double> picked;
  for (const double level : peak_db) {
    if (!std::isnan(level)) picked.push_back(level);
  }
  if (picked.empty()) return echoes;
  std::nth_element(picked.begin(), picked.begin() + picked.size() / 2, picked.end());
  const double weakest = picked[picked.size() / 2] - rule.swath_window_db;
  for (std::uint32_t column = 0; column < scan.width; ++column) {
    if (peak_db[column] < weakest) echoes[column] = {};
  }
  return echoes;
}

}  // namespace

double level_db(const io::Scan& scan, std::uint32_t u, std::uint32_t v) {
  const double intensity = scan.intensity(u, v);
  const std::optional<io::DbScale>& db = scan.metadata.db;
  return db ? db->db(intensity) : 10.0 * std::log10(std::max(intensity, 1e-9));
}

double row_of_range(const io::Scan& scan, double range_m) {
  const RowScale s = row_scale(scan);
  return (range_m - s.origin_m) / s.metres_per_row;
}

double range_of_row(const io::Scan& scan, double row) {
  const RowScale s = row_scale(scan);
  return s.origin_m + row * s.metres_per_row;
}

std::vector<BottomEcho> detect_bottom(const io::Scan& scan, const io::PixelRect& valid,
                                      const BottomDetection& rule) {
  return find(scan, valid, rule, false);
}

std::vector<BottomEcho> bottom_echoes(const io::Scan& scan, const io::PixelRect& valid,
                                      const BottomDetection& rule) {
  const bool sounders = scan.bottom_range_m.size() == scan.width;
  return find(scan, valid, rule, sounders);
}

}  // namespace echoslice::reconstruction
