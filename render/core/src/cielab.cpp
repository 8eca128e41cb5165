#include "echoslice/render/core/cielab.hpp"

#include <algorithm>
#include <cmath>

#include <glm/geometric.hpp>
#include <glm/mat3x3.hpp>

#include "echoslice/io/core/assert.hpp"

namespace echoslice::render {

namespace {

const glm::dvec3 kWhiteD50{0.964212, 1.0, 0.825188};
constexpr double kEpsilon = 216.0 / 24389.0;
constexpr double kKappa = 24389.0 / 27.0;

// Linear sRGB ↔ XYZ(D50), Bradford-adapted (Lindbloom's matrices). GLM is column-major:
// the initialiser lists columns, so these are the transposes of the printed rows.
const glm::dmat3 kRgbToXyz =
    glm::transpose(glm::dmat3(0.4360747, 0.3850649, 0.1430804, 0.2225045, 0.7168786, 0.0606169,
                              0.0139322, 0.0971045, 0.7141733));
const glm::dmat3 kXyzToRgb =
    glm::transpose(glm::dmat3(3.1338561, -1.6168667, -0.4906146, -0.9787684, 1.9161415, 0.0334540,
                              0.0719453, -0.2289914, 1.4052427));

double decode(double c) { return c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4); }
double encode(double c) {
  return c <= 0.0031308 ? 12.92 * c : 1.055 * std::pow(c, 1.0 / 2.4) - 0.055;
}
double f(double t) { return t > kEpsilon ? std::cbrt(t) : (kKappa * t + 16.0) / 116.0; }
double f_inverse(double t) {
  const double t3 = t * t * t;
  return t3 > kEpsilon ? t3 : (116.0 * t - 16.0) / kKappa;
}

}  // namespace

glm::dvec3 srgb_to_lab(const glm::dvec3& rgb) {
  const glm::dvec3 linear{decode(rgb.r), decode(rgb.g), decode(rgb.b)};
  const glm::dvec3 xyz = kRgbToXyz * linear / kWhiteD50;
  const double fx = f(xyz.x), fy = f(xyz.y), fz = f(xyz.z);
  return {116.0 * fy - 16.0, 500.0 * (fx - fy), 200.0 * (fy - fz)};
}

glm::dvec3 lab_to_srgb(const glm::dvec3& lab) {
  const double fy = (lab.x + 16.0) / 116.0;
  const double fx = fy + lab.y / 500.0;
  const double fz = fy - lab.z / 200.0;
  const double y = lab.x > kKappa * kEpsilon ? fy * fy * fy : lab.x / kKappa;
  const glm::dvec3 xyz = glm::dvec3(f_inverse(fx), y, f_inverse(fz)) * kWhiteD50;
  const glm::dvec3 linear = kXyzToRgb * xyz;
  return {std::clamp(encode(std::max(linear.r, 0.0)), 0.0, 1.0),
          std::clamp(encode(std::max(linear.g, 0.0)), 0.0, 1.0),
          std::clamp(encode(std::max(linear.b, 0.0)), 0.0, 1.0)};
}

glm::dvec3 shadow_palette_colour(const glm::dvec3& object_lab, double radius, glm::dvec2 hue_ab,
                                 double t, int count) {
  ECHOSLICE_ASSERT(radius > 0.0 && count >= 2 && glm::length(hue_ab) > 0.0,
                   "a palette has a radius, a hue and at least two colours");
  const double darkening = radius * (1.0 - t / (count - 1));  // ΔL*, linear in t
  const double chroma = std::sqrt(std::max(radius * radius - darkening * darkening, 0.0));
  const glm::dvec2 ab = glm::dvec2(object_lab.y, object_lab.z) + chroma * glm::normalize(hue_ab);
  return {object_lab.x - darkening, ab.x, ab.y};
}

std::vector<glm::dvec3> shadow_palette(const glm::dvec3& object_lab, double radius,
                                       glm::dvec2 hue_ab, int count) {
  std::vector<glm::dvec3> palette;
  for (int i = 0; i < count; ++i)
    palette.push_back(shadow_palette_colour(object_lab, radius, hue_ab, i, count));
  return palette;
}

}  // namespace echoslice::render
