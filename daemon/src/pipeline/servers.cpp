#include "echoslice/daemon/pipeline/servers.hpp"

#include <optional>
#include <string_view>

#include <spdlog/spdlog.h>

#include "echoslice/daemon/serve/video/video_streamer.hpp"

namespace echoslice::daemon {

void start_servers(LiveDaemon& daemon) {
  const DaemonConfig& config = daemon.config();
  std::unique_ptr<FrameStreamServer> frame_stream;
  std::unique_ptr<HttpServer> http;
  // The frame stream before HTTP, whose threads read its status.
  if (config.frame_stream.enabled) {
    FrameStreamConfig stream = config.frame_stream;
    stream.jpeg_quality = config.http.jpeg_quality;
    frame_stream = std::make_unique<FrameStreamServer>(stream, daemon.frames());
    spdlog::info("frame stream on {} ({} by default)", frame_stream->status().address,
                 to_string(stream.format));
  }
  if (config.http.enabled) {
    // The status route reads the frame stream's status: it is the daemon's from here on.
    daemon.serve(std::move(frame_stream), nullptr);
    HttpConfig http_config = config.http;
    http_config.hls_directory = config.video.hls_directory;
    http = std::make_unique<HttpServer>(
        http_config, daemon.frames(), [&daemon] { return daemon.snapshot(); },
        [&daemon](std::string_view command) {
          const auto latest = daemon.frames().latest();
          return daemon.controls().apply(command,
                                         latest ? std::optional(latest->camera) : std::nullopt);
        },
        [&daemon](unsigned status, const std::string& why) {
          return daemon.controls().refuse(status, why);
        });
    spdlog::info("serving {}", http->url());
  }
  daemon.serve(std::move(frame_stream), std::move(http));
  if (config.video.enabled()) {
    daemon.serve_video(
        std::make_unique<VideoStreamer>(config.video, daemon.frames(), config.max_frame_rate_hz));
  }
}

}  // namespace echoslice::daemon
