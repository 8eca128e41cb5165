#pragma once
// The sea bottom in each beam of a sonar scan (docs/rendering.md, "Sea bottom"). A sounder
// reports the bottom where the echo's energy is centred (Kongsberg's amplitude detection);
// the seabed begins where that echo begins, its top edge, which is what is left out of
// outlines and schools, a back-step above it. Both are found on each beam (column) from the
// level in dB along it:
// - the level is smoothed over `smoothing_rows` rows (a running mean of dB), and its peak
//   beyond `min_range_m` is the candidate; it is the bottom only if it stands `margin_db`
//   above the beam's median level (the water column), else the beam has none; a candidate
//   whose echo (below) reaches back to the first searched row is the transducer's ringing,
//   and the search resumes beyond its echo; a pick whose smoothed peak is more than
//   `swath_window_db` below the median of the scan's picks' is no bottom either (a school or
//   a side lobe in a beam that does not reach the bottom: the seabed is the swath's strongest
//   echo);
// - the echo is the run of rows around the peak whose smoothed level is within
//   `echo_window_db` of it; the bottom is its power centroid (Σ range·10^(L/10) / Σ 10^(L/10)
//   over its raw levels L);
// - the top is where the echo's raw levels begin: the first row of the run whose raw level
//   is within `echo_window_db` of the smoothed peak, moved up over the rows just above it
//   that are too; the top is that row's upper edge.
// Where a scan carries the sounder's own bottom (Scan::bottom_range_m), its ranges are kept
// and only the tops are found, from the smoothed peak within `smoothing_rows` of each pick.

#include <cstdint>
#include <limits>
#include <vector>

#include "echoslice/io/core/scan.hpp"

namespace echoslice::reconstruction {

struct BottomDetection {
  double min_range_m = 1.0;  // nearer rows hold the transducer's ringing
  std::uint32_t smoothing_rows = 7;
  double echo_window_db = 15.0;
  double margin_db = 10.0;
  double swath_window_db = 15.0;

  bool operator==(const BottomDetection&) const = default;
};

// Ranges as the geometry measures rows (ρ in a fan; y in a cartesian plane), NaN for none.
struct BottomEcho {
  float range_m = std::numeric_limits<float>::quiet_NaN();      // the bottom (the centroid)
  float top_range_m = std::numeric_limits<float>::quiet_NaN();  // where its echo begins
};

// One per column of the scan; columns outside `valid` have none. Levels are the intensities
// in dB by the scan's metadata.db, or 10·log10 of the intensity (taken as a power) without.
std::vector<BottomEcho> detect_bottom(const io::Scan& scan, const io::PixelRect& valid,
                                      const BottomDetection& rule = {});

// As detect_bottom, but with the sounder's bottom where the scan carries one.
std::vector<BottomEcho> bottom_echoes(const io::Scan& scan, const io::PixelRect& valid,
                                      const BottomDetection& rule = {});

// A pixel's level in dB: by the scan's metadata.db, or 10·log10 of the intensity (taken as a
// power) without one. What the bottom and sonar's near field (near_field.hpp) are found on.
double level_db(const io::Scan& scan, std::uint32_t u, std::uint32_t v);

// Pixel row coordinate (row v's centre at v + 0.5) of a range, and back.
double row_of_range(const io::Scan& scan, double range_m);
double range_of_row(const io::Scan& scan, double row);

}  // namespace echoslice::reconstruction
