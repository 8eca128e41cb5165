#include "config/config_value.hpp"

#include <limits>

#include <nlohmann/json.hpp>

#include "echoslice/io/core/toml_reading.hpp"

namespace echoslice::daemon::config {

namespace {

using nlohmann::json;

template <typename FromToml, typename FromJson>
auto visit(const std::variant<const toml::node*, const json*>& value, FromToml from_toml,
           FromJson from_json) {
  if (const auto* node = std::get_if<const toml::node*>(&value)) return from_toml(**node);
  return from_json(*std::get<const json*>(value));
}

}  // namespace

bool ConfigValue::is_integer() const {
  return visit(
      value_, [](const toml::node& n) { return n.is_integer(); },
      [](const json& j) { return j.is_number_integer(); });
}

bool ConfigValue::is_number() const {
  return visit(
      value_, [](const toml::node& n) { return n.is_number(); },
      [](const json& j) { return j.is_number(); });
}

bool ConfigValue::is_boolean() const {
  return visit(
      value_, [](const toml::node& n) { return n.is_boolean(); },
      [](const json& j) { return j.is_boolean(); });
}

bool ConfigValue::is_string() const {
  return visit(
      value_, [](const toml::node& n) { return n.is_string(); },
      [](const json& j) { return j.is_string(); });
}

bool ConfigValue::is_array() const {
  return visit(
      value_, [](const toml::node& n) { return n.is_array(); },
      [](const json& j) { return j.is_array(); });
}

std::optional<std::int64_t> ConfigValue::integer() const {
  return visit(
      value_,
      // value_exact, not value<>: a real number out of range would be converted (UB).
      [](const toml::node& n) { return n.value_exact<std::int64_t>(); },
      [](const json& j) -> std::optional<std::int64_t> {
        if (j.is_number_unsigned()) {
          const auto u = j.get<std::uint64_t>();
          if (u > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max())) {
            return std::nullopt;
          }
          return static_cast<std::int64_t>(u);
        }
        if (j.is_number_integer()) return j.get<std::int64_t>();
        return std::nullopt;
      });
}

double ConfigValue::number() const {
  return visit(
      value_, [](const toml::node& n) { return io::toml_number(n); },
      [](const json& j) { return j.get<double>(); });
}

bool ConfigValue::boolean() const {
  return visit(
      value_, [](const toml::node& n) { return n.value<bool>().value(); },
      [](const json& j) { return j.get<bool>(); });
}

std::string ConfigValue::text() const {
  return visit(
      value_, [](const toml::node& n) { return n.value<std::string>().value(); },
      [](const json& j) { return j.get<std::string>(); });
}

std::size_t ConfigValue::size() const {
  return visit(
      value_,
      [](const toml::node& n) -> std::size_t {
        const toml::array* array = n.as_array();
        return array == nullptr ? 0 : array->size();
      },
      [](const json& j) -> std::size_t { return j.is_array() ? j.size() : 0; });
}

ConfigValue ConfigValue::at(std::size_t index) const {
  return visit(
      value_, [&](const toml::node& n) { return ConfigValue(*n.as_array()->get(index)); },
      [&](const json& j) { return ConfigValue(j.at(index)); });
}

}  // namespace echoslice::daemon::config
