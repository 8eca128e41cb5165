#include "echoslice/io/recordings/sonar_amplitude.hpp"

#include <algorithm>
#include <string>

#include <fmt/format.h>

#include "recording_support.hpp"

namespace echoslice::io {

float DbRange::intensity(double db) const {
  const double t = (db - min_db) / (max_db - min_db);
  return static_cast<float>(std::clamp(t, 0.0, 1.0));
}

Result<DbRange> parse_db_range(std::string_view text) {
  const std::size_t comma = text.find(',');
  std::optional<double> low, high;
  if (comma != std::string_view::npos) {
    low = detail::parse_double(text.substr(0, comma));
    high = detail::parse_double(text.substr(comma + 1));
  }
  if (!low || !high || !(*low < *high)) {
    return Error{fmt::format(
        "dB range \"{}\" must be MIN,MAX in decibels with MIN < MAX (e.g. -40,20)", text)};
  }
  return DbRange{*low, *high};
}

}  // namespace echoslice::io
