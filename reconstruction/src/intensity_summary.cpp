#include "echoslice/reconstruction/intensity_summary.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "echoslice/io/core/assert.hpp"

namespace echoslice::reconstruction {

namespace {

std::uint32_t cell_edge(std::uint32_t start, std::uint32_t length, std::uint32_t k) {
  return start + static_cast<std::uint32_t>(std::uint64_t{k} * length / kCoverageGrid);
}

// One pass over the valid pixels, row by row: the cell of a pixel changes at most
// kCoverageGrid times per row, so the column edges are worked out once.
template <class T>
void summarise_raw(const io::Scan& scan, const io::PixelRect& valid, float scale,
                   IntensitySummary& summary) {
  std::array<std::uint32_t, kCoverageGrid + 1> columns{};
  for (std::uint32_t i = 0; i <= kCoverageGrid; ++i)
    columns[i] = cell_edge(valid.x, valid.width, i);
  summary.cell_max.fill(0.0f);
  const float to_bin = static_cast<float>(kHistogramBins) / scale;
  for (std::uint32_t j = 0; j < kCoverageGrid; ++j) {
    const std::uint32_t v0 = cell_edge(valid.y, valid.height, j);
    const std::uint32_t v1 = cell_edge(valid.y, valid.height, j + 1);
    for (std::uint32_t v = v0; v < v1; ++v) {
      const std::uint8_t* row = scan.pixels.data() + std::size_t{v} * scan.width * sizeof(T);
      for (std::uint32_t i = 0; i < kCoverageGrid; ++i) {
        T brightest{};
        for (std::uint32_t u = columns[i]; u < columns[i + 1]; ++u) {
          T value;
          std::memcpy(&value, row + std::size_t{u} * sizeof(T), sizeof(T));
          brightest = std::max(brightest, value);
          const float bin = std::clamp(static_cast<float>(value) * to_bin, 0.0f,
                                       static_cast<float>(kHistogramBins - 1));
          ++summary.histogram[static_cast<std::size_t>(bin)];
        }
        float& cell = summary.cell_max[std::size_t{j} * kCoverageGrid + i];
        cell = std::max(cell, static_cast<float>(brightest) / scale);
      }
    }
  }
}

}  // namespace

IntensitySummary summarise_intensities(const io::Scan& scan) {
  return summarise_intensities(scan, scan.valid_rect());
}

IntensitySummary summarise_intensities(const io::Scan& scan, const io::PixelRect& valid) {
  ECHOSLICE_ASSERT(scan.pixels.size() >= std::size_t{scan.width} * scan.height *
                                             io::bytes_per_pixel(scan.pixel_format),
                   "a summarised scan holds its pixels");
  ECHOSLICE_ASSERT(valid.x + valid.width <= scan.width && valid.y + valid.height <= scan.height,
                   "the summarised extent lies inside the scan");
  IntensitySummary summary;
  switch (scan.pixel_format) {
    case io::PixelFormat::U8:
      summarise_raw<std::uint8_t>(scan, valid, 255.0f, summary);
      break;
    case io::PixelFormat::U16:
      summarise_raw<std::uint16_t>(scan, valid, 65535.0f, summary);
      break;
    case io::PixelFormat::F32:
      summarise_raw<float>(scan, valid, 1.0f, summary);
      break;
  }
  return summary;
}

io::PixelRect coverage_cell(const io::PixelRect& valid, std::uint32_t i, std::uint32_t j) {
  ECHOSLICE_ASSERT(i < kCoverageGrid && j < kCoverageGrid, "cell beyond the coverage grid");
  const std::uint32_t x0 = cell_edge(valid.x, valid.width, i);
  const std::uint32_t x1 = cell_edge(valid.x, valid.width, i + 1);
  const std::uint32_t y0 = cell_edge(valid.y, valid.height, j);
  const std::uint32_t y1 = cell_edge(valid.y, valid.height, j + 1);
  return {x0, y0, x1 - x0, y1 - y0};
}

void IntensityHistogram::add(const IntensitySummary& summary) {
  for (std::size_t b = 0; b < kHistogramBins; ++b) {
    counts_[b] += summary.histogram[b];
    total_ += summary.histogram[b];
  }
}

double IntensityHistogram::quantile(double q) const {
  if (total_ == 0) return 0.0;
  const double wanted = std::clamp(q, 0.0, 1.0) * static_cast<double>(total_);
  double below = 0.0;
  for (std::size_t b = 0; b < kHistogramBins; ++b) {
    const double in_bin = static_cast<double>(counts_[b]);
    if (in_bin > 0.0 && below + in_bin >= wanted) {
      return (static_cast<double>(b) + (wanted - below) / in_bin) / kHistogramBins;
    }
    below += in_bin;
  }
  return 1.0;
}

}  // namespace echoslice::reconstruction
