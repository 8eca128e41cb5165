#pragma once
// What the daemon reports of itself: its sources, queue, store, frames, controls, reloads and
// servers, as one value, with the three ways it is written out (/status JSON, the log's
// status line, Prometheus /metrics). GL-free: the servers and their tests use it without the
// pipeline that fills it (live_daemon.hpp).

#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "echoslice/io/core/scan_metadata.hpp"
#include "echoslice/io/wire/wire_protocol.hpp"
#include "echoslice/reconstruction/school_detection.hpp"
#include "echoslice/render/core/frame_quality.hpp"

namespace echoslice::daemon {

struct SourceStatus {
  std::string description;
  bool running = true;
  std::uint64_t connections = 0;
  std::uint64_t bytes = 0;
  std::uint64_t accepted = 0;
  std::array<std::uint64_t, io::kFrameRejectionCount> rejected{};
  std::uint64_t rejected_total = 0;
  double accepted_per_s = 0.0;  // over the last status interval
  double megabytes_per_s = 0.0;
  std::uint64_t filtered = 0;  // through the source's filter stage (none: 0)
  double mean_filter_ms = 0.0;
  // A listening source (io::SourceCounters says which): connections open, refused over
  // source.max_connections, closed after source.idle_timeout_s, accepts failed.
  bool listens = false;
  std::uint64_t connections_open = 0;
  std::uint64_t connections_refused = 0;
  std::uint64_t connections_idle_closed = 0;
  std::uint64_t accept_failures = 0;
  // A source that reassembles datagrams (UDP): what its reassembly holds now, and its bounds.
  bool reassembles = false;
  std::uint64_t reassembly_bytes = 0;
  std::uint64_t reassembly_scans = 0;
};

// The HTTP server's side (http_server.hpp).
struct HttpStatus {
  std::string url;                   // "http://ADDRESS:PORT/" with the port actually bound
  std::uint32_t clients = 0;         // connections open now
  std::uint32_t stream_clients = 0;  // of them, on /stream.mjpg
  std::uint64_t requests = 0;
  std::uint64_t refused_clients = 0;  // over http.max_clients
  std::uint64_t bad_requests = 0;     // answered 4xx
  std::uint64_t stream_parts = 0;     // MJPEG parts sent, all clients
  std::uint32_t websocket_clients = 0;
  std::uint64_t websocket_frames = 0;  // frames sent, all WebSocket clients
  std::uint64_t rate_limited = 0;      // requests and commands answered 429
  std::uint64_t jpeg_encoded = 0;
  double last_jpeg_ms = 0.0;
  std::uint64_t png_encoded = 0;
  double last_png_ms = 0.0;
};

// The raw frame stream's side (frame_stream_server.hpp).
struct FrameStreamStatus {
  std::string address;  // "ADDRESS:PORT" with the port actually bound
  std::uint32_t clients = 0;
  std::uint64_t refused_clients = 0;  // over output.frame_stream_max_clients
  std::uint64_t bad_commands = 0;     // client bytes that were not a command (connection closed)
  std::uint64_t frames_sent = 0;      // all clients
  std::uint64_t bytes_sent = 0;
  std::uint64_t jpeg_encoded = 0;
  double last_jpeg_ms = 0.0;
};

// The H.264 video's side (serve/video/video_streamer.hpp).
struct VideoStatus {
  std::string rtsp_url;  // "" when off
  std::filesystem::path hls_directory;
  double rate_hz = 0.0;
  std::uint32_t bitrate_kbps = 0;
  std::uint64_t pictures = 0;      // encoded
  std::uint64_t repeated = 0;      // pictures of a frame already sent (the renderer slower)
  std::uint64_t bytes = 0;         // H.264 bytes encoded (SEI included)
  std::uint32_t rtsp_clients = 0;  // connected now
  std::uint64_t rtsp_clients_total = 0;
  double last_encode_ms = 0.0;  // a picture from its push to its encoded bytes
};

// What the newest frame shows of the data (render/core/view_defaults.hpp decides it unless
// the user chose): for a page that draws its own colour scale and says what it looks at.
struct ViewStatus {
  std::string modality = "unknown";        // io::Modality
  std::array<double, 2> window{0.0, 1.0};  // the intensities the colour scale spans
  std::string units;                       // "Sv dB", "amplitude dB", "intensity"
  std::string lo_label, hi_label;          // the window's ends in those units
  // Straight RGBA, lo to hi, opacity relative to the most opaque (as drawn on frames).
  std::vector<std::array<double, 4>> strip;
  std::optional<double> visible_from;  // intensity where the strip stops being transparent
  bool on_frame = false;               // render.colour_scale: the frames carry it too
  bool following = false;              // camera.follow in effect
  double near_field_m = 0.0;           // the depth left out of each scan (render.near_field)
  double outline_threshold = 0.0;      // in force (outline.threshold "auto": the data's)
};

// Fish schools found as the pings arrive (reconstruction/school_detection.hpp).
struct SchoolsStatus {
  std::uint64_t opened = 0;
  std::uint64_t closed = 0;   // reported: long and high enough
  std::uint64_t dropped = 0;  // closed below the minimum size
  std::uint64_t merged = 0;   // absorbed into an older school
  std::uint32_t open = 0;
  double threshold = 0.0;  // in force: outline.threshold
  std::optional<io::DbScale> db;
  // The open schools and the newest closed ones, at most kListedSchools, by id.
  std::vector<reconstruction::School> listed;
};
inline constexpr std::size_t kListedSchools = 32;

struct DaemonStatus {
  double uptime_s = 0.0;
  std::string renderer;  // GL_RENDERER
  std::vector<SourceStatus> sources;
  std::size_t queued = 0;
  std::uint64_t stored = 0;   // scans that entered the store
  std::uint64_t refused = 0;  // scans the store refused (out of time order, too large)
  // Of the stored, those evicted while still queued: a store's worth of newer scans arrived
  // while one frame rendered, so no frame could have shown them (ScanQueue superseding).
  std::uint64_t superseded = 0;
  std::uint32_t live_scans = 0;
  std::uint64_t frames = 0;
  std::uint64_t scans_without_own_frame = 0;  // frames skipped because the renderer lagged
  double frames_per_s = 0.0;
  double last_render_ms = 0.0;
  // The frame-time budget (docs/rendering.md, "Frame budget"): the newest frame's quality,
  // frames rendered at each level (index = level), the smoothed estimate of a full-quality
  // frame (ms; 0 before the first frame).
  render::FrameQuality quality;
  std::vector<std::uint64_t> frames_at_level;
  double full_quality_ms = 0.0;
  double newest_scan_time_s = 0.0;
  // Seconds since a scan last entered the store, by this machine's clock (the scans' own
  // times may be a replay's or a simulation's); negative before the first.
  double newest_scan_age_s = -1.0;
  // The control API (controls.hpp): the settings in force as a JSON object, commands taken
  // and refused, and the version the newest frame was rendered with.
  std::string controls_json = "{}";
  std::uint64_t control_accepted = 0;
  std::uint64_t control_refused = 0;
  std::uint64_t rendered_settings_version = 0;
  // Configuration reloads (SIGHUP): applied, refused (the file unusable), the last refusal.
  std::uint64_t reloads_applied = 0;
  std::uint64_t reloads_failed = 0;
  std::string last_reload_error;
  std::optional<ViewStatus> view;  // none before the first frame
  SchoolsStatus schools;
  std::optional<HttpStatus> http;                 // none: no HTTP server
  std::optional<FrameStreamStatus> frame_stream;  // none: output.frame_stream off
  std::optional<VideoStatus> video;               // none: output.rtsp and output.hls off
};

std::string status_json(const DaemonStatus& status);
std::string status_line(const DaemonStatus& status);
// Prometheus text exposition format (version 0.0.4).
std::string metrics_text(const DaemonStatus& status);

}  // namespace echoslice::daemon
