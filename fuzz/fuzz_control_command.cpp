// The control API's command handler (docs/protocol.md, "Control") on arbitrary text, from
// both a default camera and none: every input is accepted or refused with a reply.

#include <cstddef>
#include <cstdint>
#include <string_view>

#include "echoslice/daemon/control/controls.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace echoslice;
  static daemon::Controls controls{daemon::RenderOptions{}};
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  render::Camera framed;
  framed.eye = {10.0, -20.0, 5.0};
  const daemon::ControlReply reply =
      controls.apply(text, size % 2 ? std::optional(framed) : std::nullopt);
  if (reply.http_status != 200 && reply.http_status != 400) __builtin_trap();
  (void)controls.state_json();
  return 0;
}
