#pragma once
// Configuration of `echosliced`: the render keys of `echoslice render` (render_config.hpp)
// plus the daemon's own sections — [daemon], [ingest], [output], [http] and the [[source]] tables.
// config/echoslice.toml documents every key. Errors are ConfigError exceptions naming the
// file (or --set / --source), the line, the key and what is accepted.

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "echoslice/daemon/config/render_config.hpp"
#include "echoslice/daemon/config/render_options.hpp"
#include "echoslice/daemon/serve/frame_stream_protocol.hpp"
#include "echoslice/filter/streamline_filter.hpp"
#include "echoslice/io/sources/igtl_client.hpp"
#include "echoslice/io/sources/replay_source.hpp"
#include "echoslice/io/sources/synthetic_source.hpp"
#include "echoslice/io/sources/tcp_scan_client.hpp"
#include "echoslice/io/sources/tcp_scan_server.hpp"
#include "echoslice/io/sources/udp_scan_receiver.hpp"
#include "echoslice/io/sources/usb_scan_source.hpp"
#include "echoslice/io/sources/watched_directory_source.hpp"
#include "echoslice/io/wire/wire_protocol.hpp"

namespace echoslice::daemon {

// `type = "tcp"`, `listen = "ADDRESS:PORT"`: the daemon listens for senders
// (`max_connections`, `idle_timeout_s`).
struct TcpListenSource {
  std::string address = "127.0.0.1";
  std::uint16_t port = 5600;
  io::TcpServerOptions options;
};

// `type = "tcp"`, `connect = "HOST:PORT"`: the daemon connects to a server of scans and
// reconnects every `reconnect_s`.
struct TcpConnectSource {
  io::TcpClientOptions options;
};

// `type = "udp"`, `listen = "ADDRESS:PORT"`: fragmented frames (docs/protocol.md, "UDP").
struct UdpListenSource {
  std::string address;
  std::uint16_t port = 0;
  io::UdpReceiverOptions options;
};

// `type = "usb"`, `device = "VID:PID"`: bulk transfers from a device (docs/protocol.md, "USB").
struct UsbSourceConfig {
  io::UsbSourceOptions options;
};

// `type = "igtl"`: an OpenIGTLink client of a PlusServer (docs/protocol.md, "OpenIGTLink").
struct IgtlSourceConfig {
  io::IgtlClientOptions options;
};

// `type = "synthetic"`: the built-in live survey. By default 10 pings a second (about 8 ×
// the ME70-like survey's own rate, so that a demo fills the store in half a minute) on a
// circle of 600 pings.
struct SyntheticSourceConfig {
  io::SyntheticSourceOptions options = live_defaults();
  static io::SyntheticSourceOptions live_defaults() {
    io::SyntheticSourceOptions o;
    o.scans_per_lap = 600;
    o.rate_hz = 10.0;
    return o;
  }
};

// `type = "replay"`: a recording (survey, PLUS sequence, KMALL) at its recorded pace.
struct ReplaySourceConfig {
  std::filesystem::path path;
  io::ReplayOptions options;
};

// `type = "watch"`: a survey directory an acquisition writes into.
struct WatchSourceConfig {
  std::filesystem::path directory;
  io::WatchedDirectoryOptions options;
};

using SourceSettings =
    std::variant<TcpListenSource, TcpConnectSource, UdpListenSource, UsbSourceConfig,
                 IgtlSourceConfig, SyntheticSourceConfig, ReplaySourceConfig, WatchSourceConfig>;

struct SourceConfig {
  std::string origin;  // "FILE:LINE" or "--source": where errors about this source point
  SourceSettings settings;
  // `filter = true` or `filter = {angle_step_deg = 15, samples = 5, length = 5, threads = 0}`:
  // speckle reduction of this source's scans before the store (docs/filtering.md).
  std::optional<filter::StreamlineFilterParams> filter;
  // The source's table as TOML with its keys sorted: whatever configured it, every key of
  // every type included, so that a reload which changes any of them is told it needs a restart.
  std::string identity = {};  // with an initializer: sources built in code may leave it out
};

// [http]: the frame and status endpoints (docs/protocol.md, "HTTP").
struct HttpConfig {
  bool enabled = true;  // http.listen = "" disables
  std::string address = "127.0.0.1";
  std::uint16_t port = 8080;  // 0: any free port (the log and the status say which)
  std::uint32_t max_clients = 64;
  std::uint32_t jpeg_quality = 85;
  // Needed by POST /control and WebSocket commands when set; control beyond loopback is
  // refused without one (a ship's LAN is not a trusted network).
  std::string control_token;
  // Per connection: requests (and WebSocket commands) over this rate are answered 429.
  std::uint32_t max_requests_per_s = 50;
  // output.hls's folder, served at /hls/ (set by the daemon from output.hls; empty: none).
  std::filesystem::path hls_directory;
};

// output.frame_stream*: the raw TCP frame stream for native clients (docs/protocol.md, "Raw
// frame stream"); off unless output.frame_stream names an address.
struct FrameStreamConfig {
  bool enabled = false;
  std::string address = "127.0.0.1";
  std::uint16_t port = 9090;  // 0: any free port (the log and the status say which)
  std::uint32_t max_clients = 16;
  FramePixelFormat format = FramePixelFormat::Jpeg;  // a client may choose another
  std::uint32_t jpeg_quality = 85;                   // http.jpeg_quality's, set by the daemon
};

// output.rtsp, output.hls, output.video_*: the frames as H.264 video (serve/video/
// video_streamer.hpp; docs/protocol.md, "Video"); off unless output.rtsp or output.hls is set.
struct VideoConfig {
  bool rtsp = false;  // rtsp://ADDRESS:PORT/live
  std::string rtsp_address = "127.0.0.1";
  std::uint16_t rtsp_port = 8554;       // 0: any free port (the log and the status say which)
  std::filesystem::path hls_directory;  // playlist live.m3u8 and its segments; empty: no HLS
  std::uint32_t bitrate_kbps = 500;
  double keyframe_interval_s = 2.0;
  bool enabled() const { return rtsp || !hls_directory.empty(); }
};

struct DaemonConfig {
  RenderOptions render;               // settings, store capacity, validation limits
  std::vector<SourceConfig> sources;  // none: one synthetic source (`ingest.default_source`)

  // [ingest]
  std::uint32_t queue_capacity = 256;  // scans between the sources and the render thread
  io::DecoderLimits decoder;           // ingest.max_frame_bytes (+ the [scan] limits)
  io::SyntheticKind default_kind = io::SyntheticKind::Sonar;  // ingest.default_source

  // [daemon]
  double max_frame_rate_hz = 10.0;  // frames at most this often, and only when scans arrived
  // The frame-time budget (render/core/frame_quality.hpp): each frame's quality is chosen to
  // render within it; none ("auto"): one frame period, 1 / max_frame_rate_hz; 0: no budget,
  // every frame the configured image.
  std::optional<double> frame_budget_ms;
  double frame_budget_in_force_ms() const {
    return frame_budget_ms ? *frame_budget_ms : 1e3 / max_frame_rate_hz;
  }
  double status_interval_s = 10.0;  // a status line in the log this often (0: never)
  std::optional<double> run_for_s;  // stop by itself after this long (tests, demos)
  // Fault injection (tests, capacity planning): the render thread sleeps this long before
  // each frame, as a slow GPU would. 0 in service.
  double render_delay_s = 0.0;

  // [output]
  std::filesystem::path frame_file = "echosliced-latest.png";  // empty: none
  double frame_file_interval_s = 1.0;  // the file is rewritten at most this often
  std::filesystem::path status_file;   // JSON status, rewritten with each status line
  FrameStreamConfig frame_stream;
  VideoConfig video;

  HttpConfig http;  // [http]
};

// The defaults: the render defaults with a store of 256 scans.
DaemonConfig default_daemon_config();
// Applies a configuration file; relative paths in it are relative to its folder.
void apply_daemon_config_file(const std::filesystem::path& file, DaemonConfig& config);
// `section.key=value` for any render or daemon key; relative paths are relative to the
// working directory.
void apply_daemon_override(std::string_view assignment, DaemonConfig& config);
// One source as a TOML inline table: `{type = "tcp", listen = "0.0.0.0:5600"}`.
void add_daemon_source(std::string_view inline_table, DaemonConfig& config);

}  // namespace echoslice::daemon
