#include "echoslice/render/core/transfer_function.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include <fmt/format.h>
#include <toml++/toml.h>

#include "echoslice/io/core/assert.hpp"
#include "echoslice/io/core/toml_reading.hpp"

namespace echoslice::render {

TransferFunction::TransferFunction(double reference_spacing_m, std::vector<TransferPoint> points)
    : reference_spacing_m_(reference_spacing_m), points_(std::move(points)) {
  ECHOSLICE_ASSERT(reference_spacing_m_ > 0.0 && !points_.empty(),
                   "a transfer function has a positive reference spacing and points");
}

io::Result<TransferFunction> TransferFunction::parse(std::string_view toml_text,
                                                     const std::string& source) {
  auto parsed = io::parse_toml(toml_text, source);
  if (!parsed) return parsed.error();
  const toml::table& table = parsed.value();
  const toml::node* spacing = table.get("reference_spacing");
  if (spacing == nullptr || !spacing->is_number() || !(io::toml_number(*spacing) > 0.0)) {
    return io::Error{
        fmt::format("{}reference_spacing must be a positive number of metres "
                    "(the path length the opacities refer to)",
                    io::location(source, io::line_of(spacing)))};
  }
  const toml::array* array = table["points"].as_array();
  if (array == nullptr || array->empty()) {
    return io::Error{
        fmt::format("{}: points must be an array of [intensity, r, g, b, opacity]", source)};
  }
  std::vector<TransferPoint> points;
  for (std::size_t i = 0; i < array->size(); ++i) {
    const toml::node* node = array->get(i);
    const toml::array* entry = node ? node->as_array() : nullptr;
    if (entry == nullptr || entry->size() != 5) {
      return io::Error{fmt::format("{}points[{}] must be [intensity, r, g, b, opacity]",
                                   io::location(source, io::line_of(node)), i)};
    }
    double values[5];
    for (std::size_t k = 0; k < 5; ++k) {
      const toml::node* v = entry->get(k);
      if (v == nullptr || !v->is_number() || !(io::toml_number(*v) >= 0.0) ||
          !(io::toml_number(*v) <= 1.0)) {
        return io::Error{fmt::format("{}points[{}][{}] must be a number in [0, 1]",
                                     io::location(source, io::line_of(node)), i, k)};
      }
      values[k] = io::toml_number(*v);
    }
    if (!points.empty() && !(values[0] > points.back().intensity)) {
      return io::Error{fmt::format(
          "{}points[{}] intensity {} is not above the previous "
          "point's {} (intensities ascend)",
          io::location(source, io::line_of(node)), i, values[0], points.back().intensity)};
    }
    points.push_back({values[0], glm::dvec4(values[1], values[2], values[3], values[4])});
  }
  for (const auto& [key, node] : table) {
    if (key.str() != "reference_spacing" && key.str() != "points") {
      return io::Error{fmt::format("{}unknown key '{}' (known: reference_spacing, points)",
                                   io::location(source, io::line_of(&node)), key.str())};
    }
  }
  return TransferFunction(io::toml_number(*spacing), std::move(points));
}

io::Result<TransferFunction> TransferFunction::from_file(const std::filesystem::path& file) {
  auto text = io::read_text_file(file, "transfer function");
  if (!text) return text.error();
  return parse(text.value(), file.string());
}

glm::dvec4 TransferFunction::evaluate(double intensity) const {
  if (intensity <= points_.front().intensity) return points_.front().rgba;
  if (intensity >= points_.back().intensity) return points_.back().rgba;
  const auto upper =
      std::upper_bound(points_.begin(), points_.end(), intensity,
                       [](double value, const TransferPoint& p) { return value < p.intensity; });
  const TransferPoint& b = *upper;
  const TransferPoint& a = *(upper - 1);
  const double t = (intensity - a.intensity) / (b.intensity - a.intensity);
  return a.rgba + t * (b.rgba - a.rgba);
}

std::vector<float> TransferFunction::tabulate(int count) const {
  std::vector<float> table(static_cast<std::size_t>(count) * 4);
  for (int i = 0; i < count; ++i) {
    const glm::dvec4 rgba = evaluate(static_cast<double>(i) / (count - 1));
    for (int c = 0; c < 4; ++c)
      table[static_cast<std::size_t>(4 * i + c)] = static_cast<float>(rgba[c]);
  }
  return table;
}

bool TransferFunction::transparent_over(double lo, double hi) const {
  if (evaluate(lo).a > 0.0 || evaluate(hi).a > 0.0) return false;
  for (const TransferPoint& p : points_) {
    if (p.intensity > lo && p.intensity < hi && p.rgba.a > 0.0) return false;
  }
  return true;
}

TransferFunction TransferFunction::thresholded(double threshold) const {
  ECHOSLICE_ASSERT(threshold >= 0.0 && threshold <= 1.0, "a threshold is an intensity in [0, 1]");
  if (threshold <= 0.0) return *this;
  const auto clear = [this](double intensity) {
    glm::dvec4 rgba = evaluate(intensity);
    rgba.a = 0.0;
    return TransferPoint{intensity, rgba};
  };
  std::vector<TransferPoint> points = {clear(0.0)};
  if (threshold >= 1.0) {
    points.push_back(clear(1.0));
    return TransferFunction(reference_spacing_m_, points);
  }
  points.push_back(clear(threshold));
  const double above = threshold + 1.0 / (kTransferTableSize - 1);
  if (above < 1.0) points.push_back({above, evaluate(above)});
  for (const TransferPoint& p : points_) {
    if (p.intensity > above) points.push_back(p);
  }
  if (points.back().intensity < 1.0) points.push_back({1.0, evaluate(1.0)});
  return TransferFunction(reference_spacing_m_, points);
}

TransferFunction windowed(const TransferFunction& shape, const IntensityWindow& window) {
  ECHOSLICE_ASSERT(window.lo >= 0.0 && window.hi <= 1.0 && window.lo < window.hi,
                   "a window lies within [0, 1], lo < hi");
  if (window == IntensityWindow{}) return shape;
  std::vector<TransferPoint> points;
  const double width = window.hi - window.lo;
  if (window.lo > 0.0) points.push_back({0.0, shape.evaluate(0.0)});
  for (const TransferPoint& p : shape.points()) {
    points.push_back({window.lo + std::clamp(p.intensity, 0.0, 1.0) * width, p.rgba});
  }
  if (window.hi < 1.0) points.push_back({1.0, shape.evaluate(1.0)});
  // Points of a shape that lie outside [0, 1] collapse onto the window's ends: keep the
  // order strict for the constructor.
  std::vector<TransferPoint> strict;
  for (const TransferPoint& p : points) {
    if (strict.empty() || p.intensity > strict.back().intensity) strict.push_back(p);
  }
  return TransferFunction(shape.reference_spacing_m(), strict);
}

TransferFunction default_transfer_function() {
  return TransferFunction(0.5, {{0.0, {0.0, 0.0, 0.0, 0.0}},
                                {0.35, {0.05, 0.15, 0.6, 0.0}},
                                {0.55, {0.1, 0.55, 0.9, 0.08}},
                                {0.75, {0.95, 0.85, 0.25, 0.35}},
                                {1.0, {1.0, 1.0, 0.9, 0.8}}});
}

TransferFunction ultrasound_transfer_function() {
  return TransferFunction(0.0005, {{0.0, {0.0, 0.0, 0.0, 0.0}},
                                   {0.4, {0.3, 0.3, 0.3, 0.0}},
                                   {0.6, {0.7, 0.65, 0.6, 0.05}},
                                   {1.0, {1.0, 1.0, 1.0, 0.6}}});
}

}  // namespace echoslice::render
