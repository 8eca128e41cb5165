#include <string_view>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "echoslice/daemon/pipeline/daemon_status.hpp"
#include "echoslice/daemon/pipeline/quality_json.hpp"

#include "echoslice/daemon/pipeline/school_json.hpp"

namespace echoslice::daemon {

std::string status_json(const DaemonStatus& status) {
  nlohmann::json sources = nlohmann::json::array();
  for (const SourceStatus& s : status.sources) {
    nlohmann::json rejected = nlohmann::json::object();
    for (std::size_t i = 0; i < s.rejected.size(); ++i) {
      if (s.rejected[i] > 0)
        rejected[io::to_string(static_cast<io::FrameRejection>(i))] = s.rejected[i];
    }
    nlohmann::json entry = {{"source", s.description},
                            {"running", s.running},
                            {"connections", s.connections},
                            {"bytes", s.bytes},
                            {"accepted", s.accepted},
                            {"rejected", s.rejected_total},
                            {"rejected_by_reason", rejected},
                            {"accepted_per_s", s.accepted_per_s},
                            {"megabytes_per_s", s.megabytes_per_s}};
    if (s.filtered > 0) entry["filter"] = {{"filtered", s.filtered}, {"mean_ms", s.mean_filter_ms}};
    if (s.listens) {
      entry["connections_open"] = s.connections_open;
      entry["connections_refused"] = s.connections_refused;
      entry["connections_idle_closed"] = s.connections_idle_closed;
      entry["accept_failures"] = s.accept_failures;
    }
    if (s.reassembles) {
      entry["reassembly"] = {{"bytes", s.reassembly_bytes}, {"scans", s.reassembly_scans}};
    }
    sources.push_back(entry);
  }
  nlohmann::json json = {
      {"uptime_s", status.uptime_s},
      {"renderer", status.renderer},
      {"sources", sources},
      {"queue", {{"queued", status.queued}}},
      {"store",
       {{"stored", status.stored},
        {"refused", status.refused},
        {"superseded", status.superseded},
        {"live_scans", status.live_scans},
        {"newest_scan_time_s", status.newest_scan_time_s},
        {"newest_scan_age_s", status.newest_scan_age_s}}},
      {"frames",
       {{"rendered", status.frames},
        {"scans_without_own_frame", status.scans_without_own_frame},
        {"per_s", status.frames_per_s},
        {"last_render_ms", status.last_render_ms},
        {"settings_version", status.rendered_settings_version},
        {"quality", quality_json(status.quality)},
        {"at_level", status.frames_at_level},
        {"full_quality_ms", status.full_quality_ms}}},
      {"control",
       {{"accepted", status.control_accepted},
        {"refused", status.control_refused},
        {"version",
         nlohmann::json::parse(status.controls_json, nullptr, false).value("version", 0)}}},
      {"controls", nlohmann::json::parse(status.controls_json, nullptr, false)},
      {"reload",
       {{"applied", status.reloads_applied},
        {"failed", status.reloads_failed},
        {"last_error", status.last_reload_error}}},
  };
  {
    const SchoolsStatus& sc = status.schools;
    nlohmann::json list = nlohmann::json::array();
    for (const reconstruction::School& school : sc.listed)
      list.push_back(school_json(school, sc.db));
    json["schools"] = {{"opened", sc.opened}, {"closed", sc.closed}, {"dropped", sc.dropped},
                       {"merged", sc.merged}, {"open", sc.open},     {"threshold", sc.threshold},
                       {"list", list}};
  }
  if (status.view) {
    const ViewStatus& v = *status.view;
    nlohmann::json strip = nlohmann::json::array();
    for (const auto& c : v.strip) strip.push_back({c[0], c[1], c[2], c[3]});
    json["view"] = {
        {"modality", v.modality},
        {"following", v.following},
        {"near_field_m", v.near_field_m},
        {"outline_threshold", v.outline_threshold},
        {"colour_scale",
         {{"window", {v.window[0], v.window[1]}},
          {"units", v.units},
          {"labels", {v.lo_label, v.hi_label}},
          {"visible_from", v.visible_from ? nlohmann::json(*v.visible_from) : nlohmann::json()},
          {"on_frame", v.on_frame},
          {"strip", strip}}}};
  }
  if (status.http) {
    const HttpStatus& h = *status.http;
    json["http"] = {{"url", h.url},
                    {"clients", h.clients},
                    {"stream_clients", h.stream_clients},
                    {"requests", h.requests},
                    {"refused_clients", h.refused_clients},
                    {"bad_requests", h.bad_requests},
                    {"stream_parts", h.stream_parts},
                    {"websocket_clients", h.websocket_clients},
                    {"websocket_frames", h.websocket_frames},
                    {"rate_limited", h.rate_limited},
                    {"jpeg", {{"encoded", h.jpeg_encoded}, {"last_ms", h.last_jpeg_ms}}},
                    {"png", {{"encoded", h.png_encoded}, {"last_ms", h.last_png_ms}}}};
  }
  if (status.frame_stream) {
    const FrameStreamStatus& f = *status.frame_stream;
    json["frame_stream"] = {{"address", f.address},
                            {"clients", f.clients},
                            {"refused_clients", f.refused_clients},
                            {"bad_commands", f.bad_commands},
                            {"frames_sent", f.frames_sent},
                            {"bytes_sent", f.bytes_sent},
                            {"jpeg", {{"encoded", f.jpeg_encoded}, {"last_ms", f.last_jpeg_ms}}}};
  }
  if (status.video) {
    const VideoStatus& v = *status.video;
    json["video"] = {{"rtsp", v.rtsp_url},
                     {"hls", v.hls_directory.string()},
                     {"rate_hz", v.rate_hz},
                     {"bitrate_kbps", v.bitrate_kbps},
                     {"pictures", v.pictures},
                     {"repeated", v.repeated},
                     {"bytes", v.bytes},
                     {"rtsp_clients", v.rtsp_clients},
                     {"rtsp_clients_total", v.rtsp_clients_total},
                     {"last_encode_ms", v.last_encode_ms}};
  }
  // Source descriptions come from configuration files, which need not be UTF-8.
  return json.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
}

namespace {

// A label value as the exposition format quotes it.
std::string label(std::string_view value) {
  std::string quoted;
  for (const char c : value) {
    if (c == '\\' || c == '"') {
      quoted += '\\';
      quoted += c;
    } else if (c == '\n') {
      quoted += "\\n";
    } else {
      quoted += c;
    }
  }
  return quoted;
}

// One metric family: its # HELP and # TYPE lines, then its samples.
class Exposition {
 public:
  void family(std::string_view name, std::string_view type, std::string_view help) {
    text_ += fmt::format("# HELP {} {}\n# TYPE {} {}\n", name, help, name, type);
    name_ = name;
  }
  template <class T>
  void sample(T value, const std::string& labels = {}) {
    text_ += labels.empty() ? fmt::format("{} {}\n", name_, value)
                            : fmt::format("{}{{{}}} {}\n", name_, labels, value);
  }
  std::string text() && { return std::move(text_); }

 private:
  std::string text_;
  std::string name_;
};

}  // namespace

std::string metrics_text(const DaemonStatus& status) {
  Exposition out;
  // A source's description may repeat (two synthetic sources): the index keeps series apart.
  auto source = [](std::size_t index, const SourceStatus& s) {
    return fmt::format("index=\"{}\",source=\"{}\"", index, label(s.description));
  };
  out.family("echoslice_uptime_seconds", "gauge", "Seconds since the daemon started.");
  out.sample(status.uptime_s);
  out.family("echoslice_source_accepted_total", "counter", "Scans accepted from a source.");
  for (std::size_t i = 0; i < status.sources.size(); ++i) {
    out.sample(status.sources[i].accepted, source(i, status.sources[i]));
  }
  out.family("echoslice_source_rejected_total", "counter",
             "Frames a source rejected, by reason (docs/protocol.md).");
  for (std::size_t i = 0; i < status.sources.size(); ++i) {
    for (std::size_t r = 0; r < status.sources[i].rejected.size(); ++r) {
      out.sample(status.sources[i].rejected[r],
                 fmt::format("{},reason=\"{}\"", source(i, status.sources[i]),
                             io::to_string(static_cast<io::FrameRejection>(r))));
    }
  }
  out.family("echoslice_source_bytes_total", "counter", "Bytes a source received.");
  for (std::size_t i = 0; i < status.sources.size(); ++i) {
    out.sample(status.sources[i].bytes, source(i, status.sources[i]));
  }
  out.family("echoslice_source_connections_total", "counter", "Connections a source took.");
  for (std::size_t i = 0; i < status.sources.size(); ++i) {
    out.sample(status.sources[i].connections, source(i, status.sources[i]));
  }
  // A family with one sample per source that has it (a listening source, a UDP one).
  const auto per_source = [&](std::string_view name, std::string_view type, std::string_view help,
                              bool SourceStatus::*has, std::uint64_t SourceStatus::*value) {
    out.family(name, type, help);
    for (std::size_t i = 0; i < status.sources.size(); ++i) {
      if (status.sources[i].*has)
        out.sample(status.sources[i].*value, source(i, status.sources[i]));
    }
  };
  per_source("echoslice_source_connections_open", "gauge",
             "Connections open now to a source that listens.", &SourceStatus::listens,
             &SourceStatus::connections_open);
  per_source("echoslice_source_connections_refused_total", "counter",
             "Connections a listening source closed as they came, over source.max_connections.",
             &SourceStatus::listens, &SourceStatus::connections_refused);
  per_source("echoslice_source_accept_failures_total", "counter",
             "Accepts that failed at a listening source (descriptors exhausted, mostly).",
             &SourceStatus::listens, &SourceStatus::accept_failures);
  per_source("echoslice_source_reassembly_bytes", "gauge",
             "Bytes a UDP source's reassembly holds now (bounded by source.max_reassembly_bytes).",
             &SourceStatus::reassembles, &SourceStatus::reassembly_bytes);
  out.family("echoslice_source_running", "gauge", "1 while a source runs, 0 once it finished.");
  for (std::size_t i = 0; i < status.sources.size(); ++i) {
    out.sample(status.sources[i].running ? 1 : 0, source(i, status.sources[i]));
  }
  out.family("echoslice_queue_scans", "gauge", "Scans queued for the render thread.");
  out.sample(status.queued);
  out.family("echoslice_store_stored_total", "counter", "Scans that entered the store.");
  out.sample(status.stored);
  out.family("echoslice_store_refused_total", "counter",
             "Scans the store refused (out of time order, too large).");
  out.sample(status.refused);
  out.family("echoslice_store_superseded_total", "counter",
             "Scans stored but evicted while still queued: a store's worth of newer scans "
             "arrived during one frame (counted in stored, never shown).");
  out.sample(status.superseded);
  out.family("echoslice_store_live_scans", "gauge", "Live scans in the store.");
  out.sample(status.live_scans);
  out.family("echoslice_frames_rendered_total", "counter", "Frames rendered.");
  out.sample(status.frames);
  out.family("echoslice_scans_without_own_frame_total", "counter",
             "Scans shown only in a later frame (the renderer lagged).");
  out.sample(status.scans_without_own_frame);
  out.family("echoslice_last_render_ms", "gauge", "Milliseconds the last frame took to render.");
  out.sample(status.last_render_ms);
  out.family("echoslice_frames_at_quality_total", "counter",
             "Frames rendered at each level of the frame-time budget's ladder (0: exactly the "
             "configured image).");
  for (std::size_t level = 0; level < status.frames_at_level.size(); ++level) {
    out.sample(status.frames_at_level[level], fmt::format("level=\"{}\"", level));
  }
  out.family("echoslice_frame_quality_level", "gauge",
             "The newest frame's level of the frame-time budget's ladder (0: exact).");
  out.sample(status.quality.level);
  out.family("echoslice_frame_budget_ms", "gauge",
             "The frame-time budget in milliseconds (0: none, every frame exact).");
  out.sample(status.quality.budget_ms);
  out.family("echoslice_schools_total", "counter",
             "Fish schools by what became of them: opened, closed (reported), dropped (closed "
             "below the minimum size), merged (absorbed into an older school).");
  out.sample(status.schools.opened, "event=\"opened\"");
  out.sample(status.schools.closed, "event=\"closed\"");
  out.sample(status.schools.dropped, "event=\"dropped\"");
  out.sample(status.schools.merged, "event=\"merged\"");
  out.family("echoslice_schools_open", "gauge", "Fish schools open now (still growing).");
  out.sample(status.schools.open);
  out.family("echoslice_control_commands_total", "counter",
             "Control commands, by outcome (refused: invalid, unauthorised or over the rate).");
  out.sample(status.control_accepted, "outcome=\"accepted\"");
  out.sample(status.control_refused, "outcome=\"refused\"");
  out.family("echoslice_config_reloads_total", "counter",
             "Configuration reloads (SIGHUP), by outcome (failed: the file was unusable).");
  out.sample(status.reloads_applied, "outcome=\"applied\"");
  out.sample(status.reloads_failed, "outcome=\"failed\"");
  if (status.http) {
    const HttpStatus& h = *status.http;
    out.family("echoslice_http_clients", "gauge", "HTTP connections open.");
    out.sample(h.clients);
    out.family("echoslice_http_stream_clients", "gauge", "HTTP clients on /stream.mjpg.");
    out.sample(h.stream_clients);
    out.family("echoslice_http_requests_total", "counter", "HTTP requests read.");
    out.sample(h.requests);
    out.family("echoslice_http_bad_requests_total", "counter", "HTTP requests answered 4xx.");
    out.sample(h.bad_requests);
    out.family("echoslice_http_refused_clients_total", "counter",
               "Connections refused over http.max_clients.");
    out.sample(h.refused_clients);
    out.family("echoslice_http_stream_parts_total", "counter", "MJPEG parts sent, all clients.");
    out.sample(h.stream_parts);
    out.family("echoslice_http_websocket_clients", "gauge", "Clients on /ws.");
    out.sample(h.websocket_clients);
    out.family("echoslice_http_websocket_frames_total", "counter",
               "Frames sent over /ws, all clients.");
    out.sample(h.websocket_frames);
    out.family("echoslice_http_rate_limited_total", "counter",
               "Requests and commands answered 429 (over http.max_requests_per_s).");
    out.sample(h.rate_limited);
    out.family("echoslice_http_frames_encoded_total", "counter", "Frames encoded, by format.");
    out.sample(h.jpeg_encoded, "format=\"jpeg\"");
    out.sample(h.png_encoded, "format=\"png\"");
    out.family("echoslice_http_last_encode_ms", "gauge",
               "Milliseconds the last frame took to encode, by format.");
    out.sample(h.last_jpeg_ms, "format=\"jpeg\"");
    out.sample(h.last_png_ms, "format=\"png\"");
  }
  if (status.frame_stream) {
    const FrameStreamStatus& f = *status.frame_stream;
    out.family("echoslice_frame_stream_clients", "gauge", "Raw frame stream clients connected.");
    out.sample(f.clients);
    out.family("echoslice_frame_stream_refused_clients_total", "counter",
               "Raw frame stream connections refused over output.frame_stream_max_clients.");
    out.sample(f.refused_clients);
    out.family("echoslice_frame_stream_bad_commands_total", "counter",
               "Raw frame stream clients closed for bytes that were not a command.");
    out.sample(f.bad_commands);
    out.family("echoslice_frame_stream_frames_sent_total", "counter",
               "Frames sent on the raw frame stream, all clients.");
    out.sample(f.frames_sent);
    out.family("echoslice_frame_stream_bytes_sent_total", "counter",
               "Bytes sent on the raw frame stream (headers and payloads), all clients.");
    out.sample(f.bytes_sent);
  }
  if (status.video) {
    const VideoStatus& v = *status.video;
    out.family("echoslice_video_pictures_total", "counter",
               "H.264 pictures encoded (output.rtsp, output.hls).");
    out.sample(v.pictures);
    out.family("echoslice_video_repeated_pictures_total", "counter",
               "H.264 pictures that repeat the frame before (the renderer slower than the video).");
    out.sample(v.repeated);
    out.family("echoslice_video_bytes_total", "counter", "H.264 bytes encoded, SEI included.");
    out.sample(v.bytes);
    out.family("echoslice_video_rtsp_clients", "gauge", "RTSP clients connected.");
    out.sample(v.rtsp_clients);
  }
  return std::move(out).text();
}

std::string status_line(const DaemonStatus& status) {
  std::string line = fmt::format(
      "{} scans live, {} stored, {} refused; {} frames ({:.1f}/s, last {:.0f} ms), {} scans "
      "shown only in a later frame",
      status.live_scans, status.stored, status.refused, status.frames, status.frames_per_s,
      status.last_render_ms, status.scans_without_own_frame);
  for (const SourceStatus& s : status.sources) {
    line += fmt::format(" | {}: {} accepted ({:.1f}/s, {:.2f} MB/s), {} rejected", s.description,
                        s.accepted, s.accepted_per_s, s.megabytes_per_s, s.rejected_total);
    if (s.filtered > 0) line += fmt::format(", filtered in {:.1f} ms", s.mean_filter_ms);
    if (!s.running) line += ", finished";
  }
  return line;
}

}  // namespace echoslice::daemon
