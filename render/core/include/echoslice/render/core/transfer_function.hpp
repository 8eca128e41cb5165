#pragma once
// 1D transfer functions: intensity → colour and opacity, piecewise linear between control
// points, read from the TOML files users write (docs/rendering.md).

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include <glm/vec4.hpp>

#include "echoslice/io/core/result.hpp"

namespace echoslice::render {

struct TransferPoint {
  double intensity = 0.0;
  glm::dvec4 rgba{0.0};  // straight colour and the opacity over reference_spacing_m
};

// An interval of intensities [lo, hi] ⊆ [0, 1], lo < hi.
struct IntensityWindow {
  double lo = 0.0;
  double hi = 1.0;
  bool operator==(const IntensityWindow&) const = default;
};

class TransferFunction {
 public:
  TransferFunction(double reference_spacing_m, std::vector<TransferPoint> points);

  // `source` names the file in messages.
  static io::Result<TransferFunction> parse(std::string_view toml_text, const std::string& source);
  static io::Result<TransferFunction> from_file(const std::filesystem::path& file);

  double reference_spacing_m() const { return reference_spacing_m_; }
  const std::vector<TransferPoint>& points() const { return points_; }

  // Linear between control points, constant beyond the first and last.
  glm::dvec4 evaluate(double intensity) const;
  // RGBA at intensities i / (count − 1): the table the renderer samples linearly.
  std::vector<float> tabulate(int count) const;
  // Whether every intensity in [lo, hi] is fully transparent.
  bool transparent_over(double lo, double hi) const;
  // The same function, fully transparent at and below `threshold` (in [0, 1]; 0 leaves it
  // as it is): an interactive cut that keeps the colours above it. The step is one table
  // entry wide (1 / (kTransferTableSize − 1)), the narrowest the renderer can show.
  TransferFunction thresholded(double threshold) const;

 private:
  double reference_spacing_m_;
  std::vector<TransferPoint> points_;
};

// The built-in default for echo intensities: transparent below 0.35, blue through yellow to
// white above, opacity rising with intensity.
TransferFunction default_transfer_function();
// Tracked freehand ultrasound (config/transfer/ultrasound.toml): grey tissue, bright
// reflectors the most opaque, opacities per 0.5 mm — the sonar default's per 0.5 m would
// leave a centimetre-sized sweep all but transparent.
TransferFunction ultrasound_transfer_function();

// A shape over a window: the point at t ∈ [0, 1] moves to lo + t · (hi − lo); below lo the
// first point's value, above hi the last's. [0, 1] leaves the function as it is.
TransferFunction windowed(const TransferFunction& shape, const IntensityWindow& window);

// Entries of the table the renderer samples (tabulate(kTransferTableSize)).
inline constexpr int kTransferTableSize = 1024;

}  // namespace echoslice::render
