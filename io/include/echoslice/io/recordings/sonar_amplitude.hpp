#pragma once
// Sonar amplitudes in decibels → scan intensities in [0, 1].

#include <optional>
#include <string_view>

#include "echoslice/io/core/result.hpp"

namespace echoslice::io {

// Linear in dB between min_db (→ 0, clear) and max_db (→ 1); outside it clamped. The default
// spans Kongsberg water-column amplitudes (TVG applied) from the noise floor of the shipped
// EM2040/EM2042 recordings (median about −50 dB) to the seabed echo (about +20 dB); see
// docs/formats.md.
struct DbRange {
  double min_db = -40.0;
  double max_db = 20.0;

  float intensity(double db) const;
  bool operator==(const DbRange&) const = default;
};

// "MIN,MAX" in dB, MIN < MAX, both finite.
Result<DbRange> parse_db_range(std::string_view text);

}  // namespace echoslice::io
