#pragma once
// Shadow transfer functions (Paper B, B.3): shadowiness S = 1 − λ ∈ [0, 1] → a shadow colour
// C_s and a blend A_s; a shaded sample's colour is (1 − A_s)·C_o + A_s·C_s. Piecewise linear
// between control points given in RGB or CIELAB (interpolated in that space), or generated
// from the palette of Fig. 4 (docs/rendering.md, "Shading").

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include <glm/vec3.hpp>
#include <glm/vec4.hpp>

#include "echoslice/io/core/result.hpp"

namespace echoslice::render {

enum class ColourSpace { Rgb, Cielab };

struct ShadowPoint {
  double shadowiness = 0.0;
  glm::dvec3 colour{0.0};  // in the function's colour space
  double blend = 0.0;
};

class ShadowTransferFunction {
 public:
  ShadowTransferFunction(ColourSpace space, std::vector<ShadowPoint> points);

  static io::Result<ShadowTransferFunction> parse(std::string_view toml_text,
                                                  const std::string& source);
  static io::Result<ShadowTransferFunction> from_file(const std::filesystem::path& file);
  // "black", "blue", "default" (the S1–S2 blend); an error lists them.
  static io::Result<ShadowTransferFunction> preset(std::string_view name);

  ColourSpace colour_space() const { return space_; }
  const std::vector<ShadowPoint>& points() const { return points_; }

  // Shadow colour (sRGB, [0, 1]) and blend at shadowiness s.
  glm::dvec4 evaluate(double shadowiness) const;
  // RGBA (colour, blend) at shadowiness i / (count − 1).
  std::vector<float> tabulate(int count) const;

 private:
  ColourSpace space_;
  std::vector<ShadowPoint> points_;
};

// Ordinary shadows: black, blend = S (the sample colour scaled by λ, as MDOS itself).
ShadowTransferFunction black_shadows();
// Paper B's blue, CIELAB (24, −16, −39), blend = S.
ShadowTransferFunction blue_shadows();
// The recommended default: S_1.5 of the palette from the object colour CIELAB (60, 0, 0) at
// distance 55 (S_0 = (5, 0, 0), B.3) toward the blue's hue (−16, −39), blend = S.
ShadowTransferFunction default_shadows();

// Entries of the table the renderer samples.
inline constexpr int kShadowTableSize = 256;

}  // namespace echoslice::render
