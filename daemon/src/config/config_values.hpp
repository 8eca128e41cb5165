#pragma once
// Reading TOML values for the configuration parsers (render keys, daemon keys): each check
// throws ConfigError naming where the value is and what is accepted.

#include <cmath>
#include <cstdint>
#include <optional>
#include <string>

#include <fmt/format.h>
#include <toml++/toml.h>
#include <glm/vec3.hpp>

#include "echoslice/daemon/config/render_config.hpp"
#include "echoslice/io/survey/toml_number.hpp"

namespace echoslice::daemon::config {

struct Where {
  std::string source;  // file or "--set"
  std::optional<int> line;
  std::string key;
  std::string prefix() const {
    return line ? fmt::format("{}:{}: {}: ", source, *line, key)
                : fmt::format("{}: {}: ", source, key);
  }
};

[[noreturn]] inline void fail(const Where& where, const std::string& message) {
  throw ConfigError(where.prefix() + message);
}

inline std::uint32_t positive_integer(const toml::node& node, const Where& where,
                                      std::uint32_t max) {
  const auto value = node.value_exact<std::int64_t>();  // not value<>: a float out of range would
                                                        // be converted (UB)
  if (!node.is_integer() || *value < 1 || *value > max) {
    fail(where, fmt::format("must be an integer from 1 to {}", max));
  }
  return static_cast<std::uint32_t>(*value);
}

inline double positive_number(const toml::node& node, const Where& where) {
  if (!node.is_number() || !(io::toml_number(node) > 0.0)) {
    fail(where, "must be a positive number");
  }
  return io::toml_number(node);
}

inline glm::dvec3 vector3(const toml::node& node, const Where& where) {
  const toml::array* array = node.as_array();
  if (array == nullptr || array->size() != 3) fail(where, "must be an array of 3 numbers");
  glm::dvec3 v;
  for (std::size_t i = 0; i < 3; ++i) {
    const toml::node* element = array->get(i);
    if (element == nullptr || !element->is_number()) fail(where, "must be an array of 3 numbers");
    v[static_cast<int>(i)] = io::toml_number(*element);
  }
  return v;
}

inline std::string text(const toml::node& node, const Where& where, const char* what) {
  if (!node.is_string()) fail(where, fmt::format("must be a string ({})", what));
  return node.value<std::string>().value();
}

inline double finite_number(const toml::node& node, const Where& where) {
  if (!node.is_number() || !std::isfinite(io::toml_number(node))) {
    fail(where, "must be a number");
  }
  return io::toml_number(node);
}

inline bool boolean(const toml::node& node, const Where& where) {
  if (!node.is_boolean()) fail(where, "must be true or false");
  return node.value<bool>().value();
}

}  // namespace echoslice::daemon::config
