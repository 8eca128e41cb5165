#pragma once
// What the defaults are fitted to, kept per stored scan beside its pixels (which live on the
// GPU): the intensity histogram of its valid extent, and the brightest intensity of each
// cell of a coarse grid over it — a transfer-function window is fitted to the first
// (render/core view_defaults.hpp), the default camera frames the cells that are not
// transparent (render/core framing.hpp).

#include <array>
#include <cstdint>

#include "echoslice/io/core/scan.hpp"

namespace echoslice::reconstruction {

// Bins of equal width over [0, 1]: intensity i falls in bin min(⌊i · bins⌋, bins − 1).
inline constexpr std::size_t kHistogramBins = 256;
// The valid extent is cut into kCoverageGrid × kCoverageGrid cells for framing.
inline constexpr std::uint32_t kCoverageGrid = 8;

struct IntensitySummary {
  std::array<std::uint32_t, kHistogramBins> histogram{};
  // Row-major, cell (i, j) at j · kCoverageGrid + i (coverage_cell gives its pixels).
  std::array<float, kCoverageGrid * kCoverageGrid> cell_max{};
};

// Every pixel of the valid extent (the scan's own, or `valid`) counts once (a full pass, on
// the thread that stores the scan).
IntensitySummary summarise_intensities(const io::Scan& scan);
IntensitySummary summarise_intensities(const io::Scan& scan, const io::PixelRect& valid);

// Cell (i, j) of `valid`: the columns and rows ⌊i · width / grid⌋ … (as StoredScan::tile).
io::PixelRect coverage_cell(const io::PixelRect& valid, std::uint32_t i, std::uint32_t j);

// Histograms of many scans added up, and read as quantiles.
class IntensityHistogram {
 public:
  void add(const IntensitySummary& summary);
  std::uint64_t total() const { return total_; }
  const std::array<std::uint64_t, kHistogramBins>& counts() const { return counts_; }
  // The intensity below which a fraction q ∈ [0, 1] of the counted pixels lie, linear
  // within a bin; 0 when nothing was counted.
  double quantile(double q) const;

 private:
  std::array<std::uint64_t, kHistogramBins> counts_{};
  std::uint64_t total_ = 0;
};

}  // namespace echoslice::reconstruction
