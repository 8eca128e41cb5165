#pragma once
// Ultrasound's near field. Next to the transducer a sweep's gain can saturate a band of rows
// (gel, skin, the probe's ring-down) that, seen along the beam, hides everything beneath it:
// the spine phantom's first 14 mm are above half scale in most of the image, and its
// vertebrae lie under them. As an ultrasound system's render box starts below the skin, the
// store leaves that band out of each scan's valid extent (docs/rendering.md, "Near field").
// Rows run away from the transducer in every geometry (io/core/scan_geometry.hpp).

#include <cstdint>
#include <optional>

#include "echoslice/io/core/scan.hpp"

namespace echoslice::reconstruction {

struct NearField {
  enum class Mode {
    Off,
    Saturated,  // "auto": ultrasound's saturated band; a sonar fan's ringing band
    Depth,      // every scan: the rows within depth_m of the image's first row
  };
  Mode mode = Mode::Off;
  double depth_m = 0.0;

  bool operator==(const NearField&) const = default;
};

// A row is saturated when at least half of the image's columns with signal (a pixel above
// kSignalIntensity somewhere in the valid extent) are at or above kSaturatedIntensity.
inline constexpr float kSignalIntensity = 0.02f;
inline constexpr float kSaturatedIntensity = 0.5f;
// The band starts within this fraction of the valid height (after rows without signal), and
// ends before half of it: a scan saturated deeper down is bright, not over-gained near the
// probe, and is left whole.
inline constexpr double kBandStartFraction = 0.05;
inline constexpr double kLargestBandFraction = 0.5;

// The rows of `valid`, from its first, up to the end of the saturated band; 0 without one.
std::uint32_t saturated_band_rows(const io::Scan& scan, const io::PixelRect& valid);

// Sonar's near field is the transducer's ringing: the rows from the first whose median level
// across the beams (dB by the scan's metadata.db, else 10·log10 of the intensity) stands
// kRingingAboveMedianDb above the scan's median level — a band of every beam at once, which
// no school or seabed is; rows past half the height are no ringing.
inline constexpr double kRingingAboveMedianDb = 20.0;
std::uint32_t ringing_band_rows(const io::Scan& scan, const io::PixelRect& valid);

// The rows within `depth_m` of the image's first row, of those in `valid`.
std::uint32_t depth_rows(const io::Scan& scan, const io::PixelRect& valid, double depth_m);

// The cut in force for a stream: one band for all scans (pairs of scans with the same valid
// extent are drawn as one). A scan's own band within kBandHysteresis of the valid height of
// it widens it to the deeper of the two (the spine sweep's bands end 141–176 rows down, and
// none of its saturated rows should show); one farther off replaces it (a probe lifted off
// the skin and put back).
inline constexpr double kBandHysteresis = 0.1;

class NearFieldCut {
 public:
  explicit NearFieldCut(NearField rule = {}) : rule_(rule) {}

  // `valid` less the near field of `scan`; updates the band in force.
  io::PixelRect apply(const io::Scan& scan, const io::PixelRect& valid);

  const NearField& rule() const { return rule_; }
  // The rows cut from the last scan applied, and their depth (0 before any).
  std::uint32_t rows_in_force() const { return rows_in_force_.value_or(0); }
  double depth_in_force_m() const { return depth_in_force_m_; }

 private:
  io::PixelRect cut(const io::Scan& scan, io::PixelRect valid, std::uint32_t rows);

  NearField rule_;
  std::optional<std::uint32_t> rows_in_force_;
  double depth_in_force_m_ = 0.0;
};

}  // namespace echoslice::reconstruction
