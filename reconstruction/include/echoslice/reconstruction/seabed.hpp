#pragma once
// The seabed of each sonar scan: the rows at and below the sea bottom, less a back-step, that
// are left out of outlines and school detection and drawn in their own style
// (docs/rendering.md, "Sea bottom"). The bottom is the sounder's where the scan carries it,
// else echoslice's own (bottom_detection.hpp); the seabed begins at its echo's top.

#include <limits>
#include <vector>

#include "echoslice/io/core/scan.hpp"
#include "echoslice/reconstruction/bottom_detection.hpp"

namespace echoslice::reconstruction {

struct Seabed {
  enum class Mode {
    Off,
    Auto,  // fan scans of sonar (or of a stream that does not say what it is)
  };
  Mode mode = Mode::Off;
  double back_step_m = 0.5;  // the seabed begins this far above the bottom echo's top
  BottomDetection detection;

  bool operator==(const Seabed&) const = default;
};

// A column without a bottom of its own between or beyond columns with one: its seabed starts
// this much shallower than theirs (the bottom may rise where no beam saw it).
inline constexpr double kFilledColumnMargin_m = 2.0;

// A column without a bottom: its seabed begins beyond any row.
inline constexpr float kNoSeabedRow = std::numeric_limits<float>::infinity();

// Whether the rule finds a seabed in scans like this one.
bool has_seabed(const io::Scan& scan, const Seabed& rule);

// Per column, the row coordinate (row v's centre at v + 0.5) where the seabed begins:
// back_step_m above the top of the bottom echo, kNoSeabedRow where the column has no bottom.
// Columns without one between or beyond columns with one take their neighbours' depth (the
// plane's y in a fan) less kFilledColumnMargin_m, so a beam the detector missed does not leave
// a gap in the seabed.
// Empty where the rule finds no seabed in such scans.
struct SeabedRows {
  std::vector<float> seabed_rows;
  std::vector<float> bottom_rows;  // the bottom itself (the echo's centroid); NaN for none
  bool from_sounder = false;       // the scan's own bottom_range_m, not echoslice's detection
};
SeabedRows seabed_rows(const io::Scan& scan, const io::PixelRect& valid, const Seabed& rule);

}  // namespace echoslice::reconstruction
