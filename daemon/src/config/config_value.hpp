#pragma once
// A configuration value as it was read — a TOML node (files, `--set`) or a JSON value (the
// control API) — and the checks the keys' setters make of it. Values pass typed, never through
// text: a control's 5 is the integer 5 as a file's is. Each check throws ConfigError naming
// where the value is and what is accepted.

#include <cstdint>
#include <optional>
#include <string>
#include <variant>

#include <fmt/format.h>
#include <toml++/toml.h>
#include <glm/vec3.hpp>
#include <nlohmann/json_fwd.hpp>

#include "echoslice/daemon/config/render_config.hpp"
#include "echoslice/io/core/toml_reading.hpp"

namespace echoslice::daemon::config {

struct Where {
  std::string source;  // file, "--set" or "control"
  std::optional<int> line;
  std::string key;
  std::string prefix() const {
    return line ? fmt::format("{}:{}: {}: ", source, *line, key)
                : fmt::format("{}: {}: ", source, key);
  }
  // The same place, for element `index` of an array value.
  Where element(std::size_t index) const {
    return {source, line, fmt::format("{}[{}]", key, index)};
  }
};

[[noreturn]] inline void fail(const Where& where, const std::string& message) {
  throw ConfigError(where.prefix() + message);
}

class ConfigValue {
 public:
  ConfigValue(const toml::node& node) : value_(&node) {}        // NOLINT: implicit by design
  ConfigValue(const nlohmann::json& value) : value_(&value) {}  // NOLINT: implicit by design

  bool is_integer() const;
  bool is_number() const;  // an integer or a real number
  bool is_boolean() const;
  bool is_string() const;
  bool is_array() const;
  // An integer's value; none where it is not an integer or lies beyond 64 bits.
  std::optional<std::int64_t> integer() const;
  // A number as a double (an integer beyond 2^53 becomes the nearest); needs is_number().
  double number() const;
  bool boolean() const;      // needs is_boolean()
  std::string text() const;  // needs is_string()
  std::size_t size() const;  // of an array; 0 for anything else
  // Element `index` of an array (index < size()).
  ConfigValue at(std::size_t index) const;

 private:
  std::variant<const toml::node*, const nlohmann::json*> value_;
};

// The value of a `--set key=VALUE` (or a control's text) as a table {value = VALUE}: VALUE is
// TOML (`8`, `0.5`, `"alpha"`, `[0, 0, 1]`), and a bare word such as `overwrite` a string.
inline toml::table parse_assigned_value(std::string_view value) {
  auto parsed = io::parse_toml("value = " + std::string(value), "--set");
  if (parsed) return std::move(parsed).value();
  return toml::table{{"value", std::string(value)}};
}

inline std::uint32_t positive_integer(const ConfigValue& value, const Where& where,
                                      std::uint32_t max) {
  const auto integer = value.integer();
  if (!integer || *integer < 1 || *integer > max) {
    fail(where, fmt::format("must be an integer from 1 to {}", max));
  }
  return static_cast<std::uint32_t>(*integer);
}

inline double positive_number(const ConfigValue& value, const Where& where) {
  if (!value.is_number() || !(value.number() > 0.0)) fail(where, "must be a positive number");
  return value.number();
}

inline double finite_number(const ConfigValue& value, const Where& where) {
  if (!value.is_number() || !std::isfinite(value.number())) fail(where, "must be a number");
  return value.number();
}

inline double non_negative_number(const ConfigValue& value, const Where& where) {
  const double number = finite_number(value, where);
  if (number < 0.0) fail(where, "must be a number ≥ 0");
  return number;
}

inline glm::dvec3 vector3(const ConfigValue& value, const Where& where) {
  if (!value.is_array() || value.size() != 3) fail(where, "must be an array of 3 numbers");
  glm::dvec3 v;
  for (std::size_t i = 0; i < 3; ++i) {
    const ConfigValue element = value.at(i);
    if (!element.is_number()) fail(where, "must be an array of 3 numbers");
    v[static_cast<int>(i)] = element.number();
  }
  return v;
}

inline std::string text(const ConfigValue& value, const Where& where, const char* what) {
  if (!value.is_string()) fail(where, fmt::format("must be a string ({})", what));
  return value.text();
}

inline bool boolean(const ConfigValue& value, const Where& where) {
  if (!value.is_boolean()) fail(where, "must be true or false");
  return value.boolean();
}

}  // namespace echoslice::daemon::config
