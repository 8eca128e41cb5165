#include "echoslice/daemon/config/config_changes.hpp"

#include <algorithm>
#include <variant>

#include <fmt/format.h>

#include "config/key_access.hpp"

namespace echoslice::daemon {

namespace {

// What a source listens on or reads from, for telling a reload that changes it.
std::string source_identity(const SourceConfig& source) {
  const auto of = [](const SourceSettings& settings) -> std::string {
    if (const auto* s = std::get_if<TcpListenSource>(&settings))
      return fmt::format("tcp listen {}:{} max_connections {} idle_timeout_s {}", s->address,
                         s->port, s->options.max_connections, s->options.idle_timeout_s);
    if (const auto* s = std::get_if<TcpConnectSource>(&settings))
      return fmt::format("tcp connect {}:{}", s->options.host, s->options.port);
    if (const auto* s = std::get_if<UdpListenSource>(&settings))
      return fmt::format(
          "udp {}:{} reassembly {} s {} scans {} bytes per sender {} in all", s->address, s->port,
          s->options.reassembly.timeout_s, s->options.reassembly.max_scans_per_sender,
          s->options.reassembly.max_bytes_per_sender, s->options.reassembly.max_bytes);
    if (const auto* s = std::get_if<UsbSourceConfig>(&settings))
      return fmt::format("usb {:04x}:{:04x} {}", s->options.device.vendor_id,
                         s->options.device.product_id, s->options.serial);
    if (const auto* s = std::get_if<IgtlSourceConfig>(&settings))
      return fmt::format("igtl {}:{} {} {}", s->options.host, s->options.port,
                         s->options.image_device, s->options.transform_device);
    if (const auto* s = std::get_if<SyntheticSourceConfig>(&settings))
      return fmt::format("synthetic {} {}", io::to_string(s->options.kind),
                         s->options.rate_hz.value_or(0.0));
    if (const auto* s = std::get_if<ReplaySourceConfig>(&settings))
      return "replay " + s->path.string();
    return "watch " + std::get<WatchSourceConfig>(settings).directory.string();
  };
  return of(source.settings) + (source.filter ? " filtered" : "");
}

}  // namespace

std::vector<std::string> restart_only_changes(const DaemonConfig& running,
                                              const DaemonConfig& next) {
  std::vector<std::string> changed;
  const auto sources_of = [](const DaemonConfig& c) {
    std::vector<std::string> ids;
    for (const SourceConfig& s : c.sources) ids.push_back(source_identity(s));
    return ids;
  };
  if (sources_of(running) != sources_of(next)) changed.emplace_back("[[source]]");
  // The daemon's sections are all restart-only but for run_for_s (Once): named by section.
  for (std::size_t i = 0; i < kDaemonKeys.size(); ++i) {
    if (kDaemonKeys[i].reload != KeyReload::Restart) continue;
    const config::KeyAccess<DaemonConfig>& key = config::kDaemonKeyAccess[i];
    const std::string section = fmt::format("[{}]", section_of(kDaemonKeys[i].name));
    if (key.get(running) != key.get(next) &&
        std::find(changed.begin(), changed.end(), section) == changed.end()) {
      changed.push_back(section);
    }
  }
  // Render keys mostly reload; the few that do not are named by key.
  for (std::size_t i = 0; i < kRenderKeys.size(); ++i) {
    if (kRenderKeys[i].reload != KeyReload::Restart) continue;
    const config::KeyAccess<RenderOptions>& key = config::kRenderKeyAccess[i];
    if (key.get(running.render) != key.get(next.render)) {
      changed.emplace_back(kRenderKeys[i].name);
    }
  }
  return changed;
}

}  // namespace echoslice::daemon
