#pragma once
// The message of the ConfigError an action throws ("no error" when it throws none): what the
// configuration tests compare with what a user should read.

#include <functional>
#include <string>

#include "echoslice/daemon/config/render_config.hpp"

namespace echoslice::daemon {

inline std::string error_of(const std::function<void()>& action) {
  try {
    action();
  } catch (const ConfigError& error) {
    return error.what();
  }
  return "no error";
}

}  // namespace echoslice::daemon
