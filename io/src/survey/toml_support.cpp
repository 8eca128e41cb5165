#include "toml_support.hpp"

#include <cstdio>
#include <fstream>
#include <system_error>

#include <fmt/format.h>

namespace echoslice::io::detail {

const char* toml_type_name(const toml::node& node) {
  switch (node.type()) {
    case toml::node_type::table:
      return "a table";
    case toml::node_type::array:
      return "an array";
    case toml::node_type::string:
      return "a string";
    case toml::node_type::integer:
      return "an integer";
    case toml::node_type::floating_point:
      return "a float";
    case toml::node_type::boolean:
      return "a boolean";
    case toml::node_type::date:
      return "a date";
    case toml::node_type::time:
      return "a time";
    case toml::node_type::date_time:
      return "a date-time";
    case toml::node_type::none:
      return "nothing";
  }
  return "unknown";
}

Result<std::vector<double>> number_array(const toml::table& table, std::string_view key,
                                         const std::filesystem::path& file, std::string_view field,
                                         std::optional<std::size_t> size,
                                         std::string_view accepted) {
  const toml::node* node = table.get(key);
  if (node == nullptr) {
    return Error{
        fmt::format("{}{} is missing ({})", location(file, std::nullopt), field, accepted)};
  }
  const toml::array* array = node->as_array();
  if (array == nullptr) {
    return Error{fmt::format("{}{} is {} (must be {})", location(file, line_of(*node)), field,
                             toml_type_name(*node), accepted)};
  }
  if (size && array->size() != *size) {
    return Error{fmt::format("{}{} has {} elements (must be {})", location(file, line_of(*node)),
                             field, array->size(), accepted)};
  }
  std::vector<double> values;
  values.reserve(array->size());
  for (std::size_t i = 0; i < array->size(); ++i) {
    const toml::node& element = *array->get(i);
    if (!element.is_number()) {
      return Error{fmt::format("{}{}[{}] is {} (must be a number)",
                               location(file, line_of(element)), field, i,
                               toml_type_name(element))};
    }
    values.push_back(toml_number(element));
  }
  return values;
}

Result<double> number_at(const toml::table& table, std::string_view key,
                         const std::filesystem::path& file, std::string_view field,
                         std::string_view accepted) {
  const toml::node* node = table.get(key);
  if (node == nullptr) {
    return Error{
        fmt::format("{}{} is missing ({})", location(file, std::nullopt), field, accepted)};
  }
  if (!node->is_number()) {
    return Error{fmt::format("{}{} is {} (must be {})", location(file, line_of(*node)), field,
                             toml_type_name(*node), accepted)};
  }
  return toml_number(*node);
}

void warn_unknown_keys(const toml::table& table, std::initializer_list<std::string_view> known,
                       const std::filesystem::path& file, std::string_view table_name,
                       std::vector<std::string>& warnings) {
  for (const auto& [key, node] : table) {
    bool is_known = false;
    for (std::string_view k : known) is_known = is_known || key.str() == k;
    if (!is_known) {
      std::string accepted;
      for (std::string_view k : known)
        accepted += fmt::format("{}{}", accepted.empty() ? "" : ", ", k);
      warnings.push_back(fmt::format("{}unknown key '{}' in {} (ignored; known keys: {})",
                                     location(file, line_of(node)), key.str(), table_name,
                                     accepted));
    }
  }
}

Result<ScanGeometry> parse_geometry(const toml::table& table, const std::filesystem::path& file,
                                    std::map<std::string, int>& lines,
                                    std::vector<std::string>& warnings) {
  for (const auto& [key, node] : table) {
    if (auto line = line_of(node)) lines[fmt::format("geometry.{}", key.str())] = *line;
  }
  const auto type = table["type"].value<std::string>();
  if (!type) {
    return Error{
        fmt::format("{}geometry.type is missing or not a string (must be \"cartesian\" "
                    "or \"fan\")",
                    location(file, line_of(table)))};
  }
  if (*type == "cartesian") {
    warn_unknown_keys(table, {"type", "spacing", "origin"}, file, "[geometry]", warnings);
    CartesianGeometry g;
    auto spacing = number_array(table, "spacing", file, "geometry.spacing", 2,
                                "2 numbers: metres per pixel along u and v");
    if (!spacing) return spacing.error();
    g.spacing_m = {spacing.value()[0], spacing.value()[1]};
    if (table.contains("origin")) {
      auto origin = number_array(table, "origin", file, "geometry.origin", 2,
                                 "2 numbers: the plane point of the image corner, metres");
      if (!origin) return origin.error();
      g.origin_m = {origin.value()[0], origin.value()[1]};
    }
    return ScanGeometry{g};
  }
  if (*type == "fan") {
    warn_unknown_keys(table,
                      {"type", "angle_start_deg", "angle_stop_deg", "beam_angles_deg",
                       "range_start_m", "range_stop_m"},
                      file, "[geometry]", warnings);
    FanGeometry g;
    if (table.contains("beam_angles_deg")) {
      auto angles = number_array(table, "beam_angles_deg", file, "geometry.beam_angles_deg",
                                 std::nullopt, "an array of beam centre angles in degrees");
      if (!angles) return angles.error();
      g.beam_angles_deg = std::move(angles.value());
      if (!g.beam_angles_deg.empty()) {
        const auto edges = fan_edge_angles_deg(g);
        g.angle_start_deg = edges[0];
        g.angle_stop_deg = edges[1];
      }
    } else {
      auto start = number_at(table, "angle_start_deg", file, "geometry.angle_start_deg",
                             "a number of degrees in (-90, 90)");
      if (!start) return start.error();
      auto stop = number_at(table, "angle_stop_deg", file, "geometry.angle_stop_deg",
                            "a number of degrees in (-90, 90)");
      if (!stop) return stop.error();
      g.angle_start_deg = start.value();
      g.angle_stop_deg = stop.value();
    }
    g.range_start_m = 0.0;
    if (table.contains("range_start_m")) {
      auto start =
          number_at(table, "range_start_m", file, "geometry.range_start_m", "a number of metres");
      if (!start) return start.error();
      g.range_start_m = start.value();
    }
    auto stop =
        number_at(table, "range_stop_m", file, "geometry.range_stop_m", "a number of metres");
    if (!stop) return stop.error();
    g.range_stop_m = stop.value();
    return ScanGeometry{g};
  }
  return Error{fmt::format("{}geometry.type is \"{}\" (must be \"cartesian\" or \"fan\")",
                           location(file, line_of(*table.get("type"))), *type)};
}

namespace {

// fmt's shortest round-trip text, with ".0" where it would read as an integer.
template <class Real>
std::string shortest_toml_float(Real value) {
  std::string text = fmt::format("{}", value);
  if (text.find_first_of(".eEni") == std::string::npos) text += ".0";
  return text;
}

}  // namespace

std::string toml_float(double value) { return shortest_toml_float(value); }
std::string toml_float(float value) { return shortest_toml_float(value); }

std::string toml_string(std::string_view value) {
  std::string out = "\"";
  for (char c : value) {
    switch (c) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\t':
        out += "\\t";
        break;
      case '\r':
        out += "\\r";
        break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          out += fmt::format("\\u{:04x}", static_cast<int>(c));
        } else {
          out += c;
        }
    }
  }
  return out + "\"";
}

std::string format_geometry(const ScanGeometry& geometry) {
  std::string out = "[geometry]\n";
  if (const auto* g = std::get_if<CartesianGeometry>(&geometry)) {
    out += "type = \"cartesian\"\n";
    out += fmt::format("spacing = [{}, {}]\n", toml_float(g->spacing_m[0]),
                       toml_float(g->spacing_m[1]));
    out +=
        fmt::format("origin = [{}, {}]\n", toml_float(g->origin_m[0]), toml_float(g->origin_m[1]));
    return out;
  }
  const auto& g = std::get<FanGeometry>(geometry);
  out += "type = \"fan\"\n";
  if (g.beam_angles_deg.empty()) {
    out += fmt::format("angle_start_deg = {}\n", toml_float(g.angle_start_deg));
    out += fmt::format("angle_stop_deg = {}\n", toml_float(g.angle_stop_deg));
  } else {
    out += "beam_angles_deg = [";
    for (std::size_t i = 0; i < g.beam_angles_deg.size(); ++i) {
      out += fmt::format("{}{}", i == 0 ? "" : ", ", toml_float(g.beam_angles_deg[i]));
    }
    out += "]\n";
  }
  out += fmt::format("range_start_m = {}\n", toml_float(g.range_start_m));
  out += fmt::format("range_stop_m = {}\n", toml_float(g.range_stop_m));
  return out;
}

Status write_text_file_atomically(const std::filesystem::path& file, const std::string& contents) {
  std::filesystem::path partial = file;
  partial.replace_extension(".partial" + file.extension().string());
  {
    std::ofstream out(partial, std::ios::binary | std::ios::trunc);
    if (!out) return Error{fmt::format("{}: cannot create file", partial.string())};
    out.write(contents.data(), static_cast<std::streamsize>(contents.size()));
    out.flush();
    if (!out) return Error{fmt::format("{}: write failed", partial.string())};
  }
  std::error_code ec;
  std::filesystem::rename(partial, file, ec);
  if (ec)
    return Error{fmt::format("{}: cannot rename into place: {}", file.string(), ec.message())};
  return Success{};
}

}  // namespace echoslice::io::detail
