// The daemon keys' setters and getters (key_access.hpp), one pair per key of
// config_keys.inc, in its order; and the endpoints and paths they share with the sources.

#include <charconv>

#include <fmt/format.h>

#include "config/key_access.hpp"

namespace echoslice::daemon::config {

using nlohmann::json;

// "ADDRESS:PORT" (the address may be an IPv6 literal in brackets).
TcpListenSource endpoint(const std::string& value, const Where& where) {
  const auto colon = value.rfind(':');
  std::uint16_t port = 0;
  if (colon == std::string::npos || colon == 0) {
    fail(where, fmt::format("\"{}\" must be ADDRESS:PORT, e.g. \"127.0.0.1:5600\"", value));
  }
  const char* first = value.data() + colon + 1;
  const char* last = value.data() + value.size();
  const auto [end, ec] = std::from_chars(first, last, port);
  if (ec != std::errc() || end != last || first == last) {
    fail(where, fmt::format("\"{}\": the port must be a number from 0 to 65535", value));
  }
  std::string address = value.substr(0, colon);
  if (address.size() > 2 && address.front() == '[' && address.back() == ']') {
    address = address.substr(1, address.size() - 2);
  }
  return {address, port, {}};
}

std::string endpoint_text(const std::string& address, std::uint16_t port) {
  return address.find(':') == std::string::npos ? fmt::format("{}:{}", address, port)
                                                : fmt::format("[{}]:{}", address, port);
}

// An "ADDRESS:PORT" key whose "" turns its server off: whether it is on; address and port
// set when it is.
bool endpoint_or_off(const ConfigValue& node, const Where& where, const char* server,
                     std::string& address, std::uint16_t& port) {
  const std::string what = fmt::format("ADDRESS:PORT, or \"\" for no {}", server);
  const std::string value = text(node, where, what.c_str());
  if (value.empty()) return false;
  const TcpListenSource at = endpoint(value, where);
  address = at.address;
  port = at.port;
  return true;
}

std::filesystem::path path_or_none(const ConfigValue& node, const Where& where,
                                   const std::filesystem::path& base) {
  const std::string value = text(node, where, "a path, or \"\" for none");
  if (value.empty()) return {};
  const std::filesystem::path path(value);
  return path.is_absolute() ? path : base / path;
}

namespace {

template <typename T>
json optional_json(const std::optional<T>& value) {
  return value ? json(*value) : json(nullptr);
}

}  // namespace

void set_daemon_max_frame_rate_hz(const ConfigValue& n, const Where& w, DaemonConfig& c,
                                  const std::filesystem::path& /*base*/) {
  c.max_frame_rate_hz = positive_number(n, w);
}
json get_daemon_max_frame_rate_hz(const DaemonConfig& c) { return c.max_frame_rate_hz; }

void set_daemon_frame_budget_ms(const ConfigValue& n, const Where& w, DaemonConfig& c,
                                const std::filesystem::path& /*base*/) {
  constexpr const char* kAccepted =
      "must be \"auto\" (one frame period), 0 (no budget) or milliseconds up to 60000";
  if (n.is_string() && n.text() == "auto") {
    c.frame_budget_ms.reset();
    return;
  }
  if (n.is_string()) fail(w, fmt::format("is \"{}\" ({})", n.text(), kAccepted));
  if (!n.is_number()) fail(w, kAccepted);
  const double ms = n.number();
  if (!(ms >= 0.0 && ms <= 60000.0)) fail(w, kAccepted);
  c.frame_budget_ms = ms;
}
json get_daemon_frame_budget_ms(const DaemonConfig& c) {
  return c.frame_budget_ms ? json(*c.frame_budget_ms) : json("auto");
}

void set_daemon_status_interval_s(const ConfigValue& n, const Where& w, DaemonConfig& c,
                                  const std::filesystem::path& /*base*/) {
  c.status_interval_s = non_negative_number(n, w);
}
json get_daemon_status_interval_s(const DaemonConfig& c) { return c.status_interval_s; }

void set_daemon_run_for_s(const ConfigValue& n, const Where& w, DaemonConfig& c,
                          const std::filesystem::path& /*base*/) {
  c.run_for_s = positive_number(n, w);
}
json get_daemon_run_for_s(const DaemonConfig& c) { return optional_json(c.run_for_s); }

void set_daemon_render_delay_s(const ConfigValue& n, const Where& w, DaemonConfig& c,
                               const std::filesystem::path& /*base*/) {
  c.render_delay_s = non_negative_number(n, w);
  if (c.render_delay_s > 60.0) fail(w, "must be at most 60 (seconds)");
}
json get_daemon_render_delay_s(const DaemonConfig& c) { return c.render_delay_s; }

void set_ingest_queue_capacity(const ConfigValue& n, const Where& w, DaemonConfig& c,
                               const std::filesystem::path& /*base*/) {
  c.queue_capacity = positive_integer(n, w, 1u << 16);
}
json get_ingest_queue_capacity(const DaemonConfig& c) { return c.queue_capacity; }

void set_ingest_max_frame_bytes(const ConfigValue& n, const Where& w, DaemonConfig& c,
                                const std::filesystem::path& /*base*/) {
  c.decoder.max_body_bytes = positive_integer(n, w, 1u << 30);
}
json get_ingest_max_frame_bytes(const DaemonConfig& c) { return c.decoder.max_body_bytes; }

void set_ingest_default_source(const ConfigValue& n, const Where& w, DaemonConfig& c,
                               const std::filesystem::path& /*base*/) {
  const auto kind = io::parse_synthetic_kind(text(n, w, "\"sonar\" or \"ultrasound\""));
  if (!kind) fail(w, "must be \"sonar\" or \"ultrasound\"");
  c.default_kind = *kind;
}
json get_ingest_default_source(const DaemonConfig& c) { return io::to_string(c.default_kind); }

// Outputs are relative to the working directory (the service's state directory), not
// to the configuration's folder (often read-only, /etc).
void set_output_frame_file(const ConfigValue& n, const Where& w, DaemonConfig& c,
                           const std::filesystem::path& /*base*/) {
  c.frame_file = path_or_none(n, w, {});
}
json get_output_frame_file(const DaemonConfig& c) { return c.frame_file.string(); }

void set_output_frame_file_interval_s(const ConfigValue& n, const Where& w, DaemonConfig& c,
                                      const std::filesystem::path& /*base*/) {
  c.frame_file_interval_s = non_negative_number(n, w);
}
json get_output_frame_file_interval_s(const DaemonConfig& c) { return c.frame_file_interval_s; }

void set_output_status_file(const ConfigValue& n, const Where& w, DaemonConfig& c,
                            const std::filesystem::path& /*base*/) {
  c.status_file = path_or_none(n, w, {});
}
json get_output_status_file(const DaemonConfig& c) { return c.status_file.string(); }

void set_output_frame_stream(const ConfigValue& n, const Where& w, DaemonConfig& c,
                             const std::filesystem::path& /*base*/) {
  c.frame_stream.enabled =
      endpoint_or_off(n, w, "frame stream", c.frame_stream.address, c.frame_stream.port);
}
json get_output_frame_stream(const DaemonConfig& c) {
  return c.frame_stream.enabled ? json(endpoint_text(c.frame_stream.address, c.frame_stream.port))
                                : json("");
}

void set_output_frame_stream_format(const ConfigValue& n, const Where& w, DaemonConfig& c,
                                    const std::filesystem::path& /*base*/) {
  const auto format = parse_frame_pixel_format(text(n, w, "\"jpeg\" or \"rgba\""));
  if (!format) fail(w, "must be \"jpeg\" or \"rgba\"");
  c.frame_stream.format = *format;
}
json get_output_frame_stream_format(const DaemonConfig& c) {
  return to_string(c.frame_stream.format);
}

void set_output_frame_stream_max_clients(const ConfigValue& n, const Where& w, DaemonConfig& c,
                                         const std::filesystem::path& /*base*/) {
  c.frame_stream.max_clients = positive_integer(n, w, 1024);
}
json get_output_frame_stream_max_clients(const DaemonConfig& c) {
  return c.frame_stream.max_clients;
}

void set_output_rtsp(const ConfigValue& n, const Where& w, DaemonConfig& c,
                     const std::filesystem::path& /*base*/) {
  c.video.rtsp = endpoint_or_off(n, w, "RTSP server", c.video.rtsp_address, c.video.rtsp_port);
}
json get_output_rtsp(const DaemonConfig& c) {
  return c.video.rtsp ? json(endpoint_text(c.video.rtsp_address, c.video.rtsp_port)) : json("");
}

void set_output_hls(const ConfigValue& n, const Where& w, DaemonConfig& c,
                    const std::filesystem::path& /*base*/) {
  c.video.hls_directory = path_or_none(n, w, {});
}
json get_output_hls(const DaemonConfig& c) { return c.video.hls_directory.string(); }

void set_output_video_bitrate_kbps(const ConfigValue& n, const Where& w, DaemonConfig& c,
                                   const std::filesystem::path& /*base*/) {
  c.video.bitrate_kbps = positive_integer(n, w, 100000);
}
json get_output_video_bitrate_kbps(const DaemonConfig& c) { return c.video.bitrate_kbps; }

void set_output_video_keyframe_interval_s(const ConfigValue& n, const Where& w, DaemonConfig& c,
                                          const std::filesystem::path& /*base*/) {
  const double value = non_negative_number(n, w);
  if (value < 0.1 || value > 60.0) fail(w, fmt::format("is {} (must be 0.1 to 60 seconds)", value));
  c.video.keyframe_interval_s = value;
}
json get_output_video_keyframe_interval_s(const DaemonConfig& c) {
  return c.video.keyframe_interval_s;
}

void set_http_listen(const ConfigValue& n, const Where& w, DaemonConfig& c,
                     const std::filesystem::path& /*base*/) {
  c.http.enabled = endpoint_or_off(n, w, "HTTP server", c.http.address, c.http.port);
}
json get_http_listen(const DaemonConfig& c) {
  return c.http.enabled ? json(endpoint_text(c.http.address, c.http.port)) : json("");
}

void set_http_max_clients(const ConfigValue& n, const Where& w, DaemonConfig& c,
                          const std::filesystem::path& /*base*/) {
  c.http.max_clients = positive_integer(n, w, 4096);
}
json get_http_max_clients(const DaemonConfig& c) { return c.http.max_clients; }

void set_http_jpeg_quality(const ConfigValue& n, const Where& w, DaemonConfig& c,
                           const std::filesystem::path& /*base*/) {
  c.http.jpeg_quality = positive_integer(n, w, 100);
}
json get_http_jpeg_quality(const DaemonConfig& c) { return c.http.jpeg_quality; }

void set_http_control_token(const ConfigValue& n, const Where& w, DaemonConfig& c,
                            const std::filesystem::path& /*base*/) {
  const std::string token = text(n, w, "a token string");
  if (token.size() < 16 || token.find_first_of(" \t\r\n") != std::string::npos) {
    fail(w, "must be at least 16 characters without spaces (e.g. from `openssl rand -hex 16`)");
  }
  c.http.control_token = token;
}
json get_http_control_token(const DaemonConfig& c) { return c.http.control_token; }

void set_http_max_requests_per_s(const ConfigValue& n, const Where& w, DaemonConfig& c,
                                 const std::filesystem::path& /*base*/) {
  c.http.max_requests_per_s = positive_integer(n, w, 100000);
}
json get_http_max_requests_per_s(const DaemonConfig& c) { return c.http.max_requests_per_s; }

std::optional<std::size_t> daemon_key_index(std::string_view name) {
  for (std::size_t i = 0; i < kDaemonKeys.size(); ++i) {
    if (kDaemonKeys[i].name == name) return i;
  }
  return std::nullopt;
}

}  // namespace echoslice::daemon::config
