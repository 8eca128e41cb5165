#include "echoslice/reconstruction/near_field.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <optional>
#include <variant>
#include <vector>

#include "echoslice/io/core/assert.hpp"
#include "echoslice/reconstruction/bottom_detection.hpp"

namespace echoslice::reconstruction {

namespace {

template <class T>
T raw_value(const io::Scan& scan, std::uint32_t u, std::uint32_t v) {
  T value;
  std::memcpy(&value, scan.pixels.data() + (std::size_t{v} * scan.width + u) * sizeof(T),
              sizeof(T));
  return value;
}

// Thresholds in the pixels' own units, so the passes compare raw values.
template <class T>
T raw_threshold(float intensity, float scale) {
  return static_cast<T>(intensity * scale);
}

template <class T>
std::uint32_t band_rows(const io::Scan& scan, const io::PixelRect& valid, float scale) {
  const T signal = raw_threshold<T>(kSignalIntensity, scale);
  const T saturated = raw_threshold<T>(kSaturatedIntensity, scale);
  // Columns with signal, and the first row with any (one pass over the valid extent).
  std::vector<std::uint8_t> has_signal(valid.width, 0);
  std::uint32_t first_signal_row = valid.y + valid.height;
  for (std::uint32_t v = valid.y; v < valid.y + valid.height; ++v) {
    bool row_has_signal = false;
    for (std::uint32_t i = 0; i < valid.width; ++i) {
      if (raw_value<T>(scan, valid.x + i, v) > signal) {
        has_signal[i] = 1;
        row_has_signal = true;
      }
    }
    if (row_has_signal) first_signal_row = std::min(first_signal_row, v);
  }
  std::vector<std::uint32_t> columns;
  for (std::uint32_t i = 0; i < valid.width; ++i) {
    if (has_signal[i]) columns.push_back(valid.x + i);
  }
  if (columns.empty()) return 0;
  const auto saturated_row = [&](std::uint32_t v) {
    std::size_t bright = 0;
    for (const std::uint32_t u : columns) bright += raw_value<T>(scan, u, v) >= saturated;
    return 2 * bright >= columns.size();
  };
  const std::uint32_t last_start =
      first_signal_row + static_cast<std::uint32_t>(kBandStartFraction * valid.height);
  const std::uint32_t largest_end =
      valid.y + static_cast<std::uint32_t>(kLargestBandFraction * valid.height);
  std::uint32_t v = first_signal_row;
  while (v <= last_start && v < largest_end && !saturated_row(v)) ++v;
  if (v > last_start || v >= largest_end) return 0;
  while (v < largest_end && saturated_row(v)) ++v;
  if (v >= largest_end) return 0;
  return v - valid.y;
}

// Metres per row along the beam.
double row_spacing_m(const io::Scan& scan) {
  if (const auto* cartesian = std::get_if<io::CartesianGeometry>(&scan.geometry)) {
    return cartesian->spacing_m[1];
  }
  const auto& fan = std::get<io::FanGeometry>(scan.geometry);
  return (fan.range_stop_m - fan.range_start_m) / std::max<std::uint32_t>(scan.height, 1);
}

}  // namespace

std::uint32_t saturated_band_rows(const io::Scan& scan, const io::PixelRect& valid) {
  ECHOSLICE_ASSERT(valid.x + valid.width <= scan.width && valid.y + valid.height <= scan.height &&
                       scan.pixels.size() >= std::size_t{scan.width} * scan.height *
                                                 io::bytes_per_pixel(scan.pixel_format),
                   "the valid extent lies inside the scan's pixels");
  if (valid.width == 0 || valid.height == 0) return 0;
  switch (scan.pixel_format) {
    case io::PixelFormat::U8:
      return band_rows<std::uint8_t>(scan, valid, 255.0f);
    case io::PixelFormat::U16:
      return band_rows<std::uint16_t>(scan, valid, 65535.0f);
    case io::PixelFormat::F32:
      return band_rows<float>(scan, valid, 1.0f);
  }
  ECHOSLICE_ASSERT(false, "unsupported pixel format");
  return 0;
}

std::uint32_t ringing_band_rows(const io::Scan& scan, const io::PixelRect& valid) {
  if (valid.width == 0 || valid.height == 0) return 0;
  const auto level = [&](std::uint32_t u, std::uint32_t v) { return level_db(scan, u, v); };
  // The scan's median level, from every fourth sample of every fourth row (the ringing is a
  // few rows of many).
  std::vector<double> sampled;
  for (std::uint32_t v = valid.y; v < valid.y + valid.height; v += 4) {
    for (std::uint32_t u = valid.x; u < valid.x + valid.width; u += 4)
      sampled.push_back(level(u, v));
  }
  std::nth_element(sampled.begin(), sampled.begin() + sampled.size() / 2, sampled.end());
  const double ringing = sampled[sampled.size() / 2] + kRingingAboveMedianDb;
  std::vector<double> row(valid.width);
  const auto ringing_row = [&](std::uint32_t v) {
    for (std::uint32_t i = 0; i < valid.width; ++i) row[i] = level(valid.x + i, v);
    std::nth_element(row.begin(), row.begin() + row.size() / 2, row.end());
    return row[row.size() / 2] >= ringing;
  };
  const std::uint32_t largest_end =
      valid.y + static_cast<std::uint32_t>(kLargestBandFraction * valid.height);
  std::uint32_t v = valid.y;
  while (v < largest_end && ringing_row(v)) ++v;
  if (v >= largest_end) return 0;
  return v - valid.y;
}

std::uint32_t depth_rows(const io::Scan& scan, const io::PixelRect& valid, double depth_m) {
  const double spacing = row_spacing_m(scan);
  if (!(spacing > 0.0) || !(depth_m > 0.0)) return 0;
  const double rows = std::ceil(depth_m / spacing - 1e-9);
  const double first_kept = std::min(rows, static_cast<double>(valid.y + valid.height));
  return first_kept > valid.y ? static_cast<std::uint32_t>(first_kept) - valid.y : 0;
}

io::PixelRect NearFieldCut::cut(const io::Scan& scan, io::PixelRect valid, std::uint32_t rows) {
  rows = std::min(rows, valid.height > 0 ? valid.height - 1 : 0);  // a row stays
  rows_in_force_ = rows;
  depth_in_force_m_ = rows * row_spacing_m(scan);
  valid.y += rows;
  valid.height -= rows;
  return valid;
}

io::PixelRect NearFieldCut::apply(const io::Scan& scan, const io::PixelRect& valid) {
  switch (rule_.mode) {
    case NearField::Mode::Off:
      return valid;
    case NearField::Mode::Depth:
      return cut(scan, valid, depth_rows(scan, valid, rule_.depth_m));
    case NearField::Mode::Saturated: {
      const io::Modality modality = scan.metadata.modality;
      const bool fan = std::holds_alternative<io::FanGeometry>(scan.geometry);
      const bool sonar =
          fan && (modality == io::Modality::Sonar || modality == io::Modality::Unknown);
      if (modality != io::Modality::Ultrasound && !sonar) return valid;
      const std::uint32_t own =
          sonar ? ringing_band_rows(scan, valid) : saturated_band_rows(scan, valid);
      const double tolerance = kBandHysteresis * valid.height;
      const bool near =
          rows_in_force_ &&
          std::abs(static_cast<double>(own) - static_cast<double>(*rows_in_force_)) <= tolerance;
      return cut(scan, valid, near ? std::max(own, *rows_in_force_) : own);
    }
  }
  ECHOSLICE_ASSERT(false, "unknown near-field mode");
  return valid;
}

}  // namespace echoslice::reconstruction
