// The configuration reader (daemon sections, render keys, sources) on arbitrary text: every
// input is a configuration or a ConfigError naming where; nothing else may escape.

#include <cstddef>
#include <cstdint>

#include "echoslice/daemon/config/daemon_config.hpp"
#include "echoslice/daemon/config/render_config.hpp"
#include "fuzz_input_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace echoslice;
  const auto file = fuzz::input_file(data, size, ".toml");
  daemon::DaemonConfig config = daemon::default_daemon_config();
  try {
    daemon::apply_daemon_config_file(file, config);
  } catch (const daemon::ConfigError&) {
    // the expected refusal
  }
  return 0;
}
