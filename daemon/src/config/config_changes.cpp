#include "echoslice/daemon/config/config_changes.hpp"

#include <variant>

#include <fmt/format.h>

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
  if (sources_of(running) != sources_of(next) || running.default_kind != next.default_kind)
    changed.emplace_back("[[source]]");
  if (running.queue_capacity != next.queue_capacity ||
      running.decoder.max_body_bytes != next.decoder.max_body_bytes)
    changed.emplace_back("[ingest]");
  if (running.max_frame_rate_hz != next.max_frame_rate_hz ||
      running.status_interval_s != next.status_interval_s ||
      running.render_delay_s != next.render_delay_s)
    changed.emplace_back("[daemon]");
  const FrameStreamConfig& a = running.frame_stream;
  const FrameStreamConfig& b = next.frame_stream;
  if (running.frame_file != next.frame_file ||
      running.frame_file_interval_s != next.frame_file_interval_s ||
      running.status_file != next.status_file || a.enabled != b.enabled || a.address != b.address ||
      a.port != b.port || a.max_clients != b.max_clients || a.format != b.format)
    changed.emplace_back("[output]");
  const HttpConfig& h = running.http;
  const HttpConfig& n = next.http;
  if (h.enabled != n.enabled || h.address != n.address || h.port != n.port ||
      h.max_clients != n.max_clients || h.jpeg_quality != n.jpeg_quality ||
      h.control_token != n.control_token || h.max_requests_per_s != n.max_requests_per_s)
    changed.emplace_back("[http]");
  if (running.render.time_to_live_s != next.render.time_to_live_s ||
      running.render.tile_grid != next.render.tile_grid ||
      running.render.limits.max_width != next.render.limits.max_width ||
      running.render.limits.max_height != next.render.limits.max_height ||
      running.render.limits.orthonormal_tolerance != next.render.limits.orthonormal_tolerance)
    changed.emplace_back("store.time_to_live_s, [scan]");
  return changed;
}

}  // namespace echoslice::daemon
