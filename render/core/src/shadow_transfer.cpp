#include "echoslice/render/core/shadow_transfer.hpp"

#include <algorithm>
#include <array>
#include <fstream>
#include <sstream>

#include <fmt/format.h>
#include <toml++/toml.h>

#include "echoslice/io/core/assert.hpp"
#include "echoslice/io/core/toml_reading.hpp"
#include "echoslice/render/core/cielab.hpp"

namespace echoslice::render {

namespace {

const glm::dvec3 kPaletteObject{60.0, 0.0, 0.0};
constexpr double kPaletteRadius = 55.0;
const glm::dvec2 kPaletteHue{-16.0, -39.0};

ShadowTransferFunction constant(ColourSpace space, glm::dvec3 colour) {
  return ShadowTransferFunction(space, {{0.0, colour, 0.0}, {1.0, colour, 1.0}});
}

io::Result<std::vector<double>> numbers(const toml::node* node, std::size_t count,
                                        const std::string& where) {
  const toml::array* array = node ? node->as_array() : nullptr;
  if (array == nullptr || array->size() != count) {
    return io::Error{fmt::format("{}: must be an array of {} numbers", where, count)};
  }
  std::vector<double> values;
  for (std::size_t i = 0; i < count; ++i) {
    const toml::node* v = array->get(i);
    if (v == nullptr || !v->is_number()) {
      return io::Error{fmt::format("{}[{}]: must be a number", where, i)};
    }
    values.push_back(io::toml_number(*v));
  }
  return values;
}

}  // namespace

ShadowTransferFunction::ShadowTransferFunction(ColourSpace space, std::vector<ShadowPoint> points)
    : space_(space), points_(std::move(points)) {
  ECHOSLICE_ASSERT(!points_.empty(), "a shadow transfer function has points");
}

io::Result<ShadowTransferFunction> ShadowTransferFunction::parse(std::string_view toml_text,
                                                                 const std::string& source) {
  auto parsed = io::parse_toml(toml_text, source);
  if (!parsed) return parsed.error();
  const toml::table& table = parsed.value();
  for (const auto& [key, node] : table) {
    if (key.str() != "colour_space" && key.str() != "points" && key.str() != "palette") {
      return io::Error{fmt::format("{}unknown key '{}' (known: colour_space, points, palette)",
                                   io::location(source, io::line_of(&node)), key.str())};
    }
  }
  if (table.contains("points") == table.contains("palette")) {
    return io::Error{fmt::format(
        "{}: give either points = [[S, c1, c2, c3, blend], ...] or a [palette] table", source)};
  }
  if (const toml::table* palette = table["palette"].as_table()) {
    for (const auto& [key, node] : *palette) {
      const std::string k(key.str());
      if (k != "object" && k != "radius" && k != "hue" && k != "index" && k != "count") {
        return io::Error{
            fmt::format("{}unknown palette key '{}' (known: object, radius, hue, index, count)",
                        io::location(source, io::line_of(&node)), k)};
      }
    }
    auto object = numbers(palette->get("object"), 3, source + ": palette.object (CIELAB)");
    if (!object) return object.error();
    auto hue = numbers(palette->get("hue"), 2, source + ": palette.hue (a*, b*)");
    if (!hue) return hue.error();
    const double radius = palette->get("radius") ? palette->get("radius")->value_or(-1.0) : -1.0;
    const double count = palette->get("count") ? palette->get("count")->value_or(-1.0) : 6.0;
    const double index = palette->get("index") ? palette->get("index")->value_or(-1.0) : -1.0;
    if (!(radius > 0.0 && radius <= 100.0)) {
      return io::Error{fmt::format(
          "{}: palette.radius must be a CIELAB distance in (0, 100] from the object colour",
          source)};
    }
    if (!(count >= 2.0 && count <= 64.0 && count == std::floor(count))) {
      return io::Error{fmt::format("{}: palette.count must be a whole number in [2, 64]", source)};
    }
    if (!(index >= 0.0 && index <= count - 1.0)) {
      return io::Error{fmt::format("{}: palette.index must lie in [0, {}] (S0 … S{})", source,
                                   count - 1.0, count - 1.0)};
    }
    if ((*hue)[0] == 0.0 && (*hue)[1] == 0.0) {
      return io::Error{
          fmt::format("{}: palette.hue must be a direction in (a*, b*), not (0, 0)", source)};
    }
    if ((*object)[0] - radius < 0.0) {
      return io::Error{
          fmt::format("{}: palette.object's L* {} minus palette.radius {} falls below black (L* 0)",
                      source, (*object)[0], radius)};
    }
    const glm::dvec3 colour =
        shadow_palette_colour({(*object)[0], (*object)[1], (*object)[2]}, radius,
                              {(*hue)[0], (*hue)[1]}, index, static_cast<int>(count));
    return constant(ColourSpace::Cielab, colour);
  }
  ColourSpace space = ColourSpace::Rgb;
  if (const toml::node* node = table.get("colour_space")) {
    const auto name = node->value<std::string>();
    if (name == "rgb") {
      space = ColourSpace::Rgb;
    } else if (name == "cielab") {
      space = ColourSpace::Cielab;
    } else {
      return io::Error{fmt::format("{}colour_space must be \"rgb\" or \"cielab\"",
                                   io::location(source, io::line_of(node)))};
    }
  }
  const toml::array* array = table["points"].as_array();
  if (array == nullptr || array->empty()) {
    return io::Error{fmt::format(
        "{}: points must be a non-empty array of [shadowiness, c1, c2, c3, blend]", source)};
  }
  std::vector<ShadowPoint> points;
  for (std::size_t i = 0; i < array->size(); ++i) {
    const std::string where =
        fmt::format("{}points[{}]", io::location(source, io::line_of(array->get(i))), i);
    auto values = numbers(array->get(i), 5, where);
    if (!values) return values.error();
    const auto& v = *values;
    if (!(v[0] >= 0.0 && v[0] <= 1.0) || !(v[4] >= 0.0 && v[4] <= 1.0)) {
      return io::Error{fmt::format("{}: shadowiness and blend must lie in [0, 1]", where)};
    }
    if (!points.empty() && !(v[0] > points.back().shadowiness)) {
      return io::Error{fmt::format("{}: shadowiness {} is not above the previous point's {}", where,
                                   v[0], points.back().shadowiness)};
    }
    if (space == ColourSpace::Rgb) {
      for (int c = 1; c <= 3; ++c) {
        if (!(v[static_cast<std::size_t>(c)] >= 0.0 && v[static_cast<std::size_t>(c)] <= 1.0)) {
          return io::Error{fmt::format("{}: RGB components must lie in [0, 1]", where)};
        }
      }
    } else if (!(v[1] >= 0.0 && v[1] <= 100.0)) {
      return io::Error{fmt::format("{}: L* must lie in [0, 100]", where)};
    }
    points.push_back({v[0], {v[1], v[2], v[3]}, v[4]});
  }
  return ShadowTransferFunction(space, std::move(points));
}

io::Result<ShadowTransferFunction> ShadowTransferFunction::from_file(
    const std::filesystem::path& file) {
  auto text = io::read_text_file(file, "shadow transfer function");
  if (!text) return text.error();
  return parse(text.value(), file.string());
}

io::Result<ShadowTransferFunction> ShadowTransferFunction::preset(std::string_view name) {
  if (name == "black") return black_shadows();
  if (name == "blue") return blue_shadows();
  if (name == "default") return default_shadows();
  return io::Error{fmt::format(
      "unknown shadow preset '{}' (known: black, blue, default; or a .toml file)", name)};
}

glm::dvec4 ShadowTransferFunction::evaluate(double s) const {
  glm::dvec3 colour;
  double blend;
  if (s <= points_.front().shadowiness) {
    colour = points_.front().colour;
    blend = points_.front().blend;
  } else if (s >= points_.back().shadowiness) {
    colour = points_.back().colour;
    blend = points_.back().blend;
  } else {
    const auto upper =
        std::upper_bound(points_.begin(), points_.end(), s,
                         [](double value, const ShadowPoint& p) { return value < p.shadowiness; });
    const ShadowPoint& b = *upper;
    const ShadowPoint& a = *(upper - 1);
    const double t = (s - a.shadowiness) / (b.shadowiness - a.shadowiness);
    colour = a.colour + t * (b.colour - a.colour);
    blend = a.blend + t * (b.blend - a.blend);
  }
  const glm::dvec3 rgb = space_ == ColourSpace::Cielab ? lab_to_srgb(colour) : colour;
  return {rgb, blend};
}

std::vector<float> ShadowTransferFunction::tabulate(int count) const {
  std::vector<float> table(static_cast<std::size_t>(count) * 4);
  for (int i = 0; i < count; ++i) {
    const glm::dvec4 v = evaluate(static_cast<double>(i) / (count - 1));
    for (int c = 0; c < 4; ++c)
      table[static_cast<std::size_t>(4 * i + c)] = static_cast<float>(v[c]);
  }
  return table;
}

ShadowTransferFunction black_shadows() { return constant(ColourSpace::Rgb, glm::dvec3(0.0)); }
ShadowTransferFunction blue_shadows() {
  return constant(ColourSpace::Cielab, {24.0, -16.0, -39.0});
}
ShadowTransferFunction default_shadows() {
  return constant(ColourSpace::Cielab,
                  shadow_palette_colour(kPaletteObject, kPaletteRadius, kPaletteHue, 1.5));
}

}  // namespace echoslice::render
