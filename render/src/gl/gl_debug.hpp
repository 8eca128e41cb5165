#pragma once
// KHR_debug messages to the log.

namespace echoslice::render::detail {

void install_debug_output();

}  // namespace echoslice::render::detail
