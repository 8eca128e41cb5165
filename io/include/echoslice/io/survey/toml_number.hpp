#pragma once
// A TOML number as a double. toml++'s value<double>() gives nothing for an integer that a
// double cannot hold exactly (beyond 2^53), and .value() on that threw
// std::bad_optional_access out of the configuration and survey-header readers (found by
// fuzz_daemon_config: `tilt = 8666660000000000000`). An integer written where a real number
// belongs is taken as the nearest double; the callers' range checks then judge it.

#include <toml++/toml.h>

#include "echoslice/io/core/assert.hpp"

namespace echoslice::io {

inline double toml_number(const toml::node& node) {
  if (const auto* integer = node.as_integer()) return static_cast<double>(integer->get());
  const auto* real = node.as_floating_point();
  ECHOSLICE_ASSERT(real != nullptr, "toml_number of a node that is not a number");
  return real->get();
}

}  // namespace echoslice::io
