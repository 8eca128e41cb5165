#include "echoslice/daemon/serve/video/video_streamer.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <map>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <vector>

#include <fmt/format.h>
#include <gst/app/gstappsink.h>
#include <gst/app/gstappsrc.h>
#include <gst/gst.h>
#include <gst/video/video.h>
#include <spdlog/spdlog.h>

#include "echoslice/daemon/serve/video/h264_sei.hpp"
#include "echoslice/daemon/serve/video/video_metadata.hpp"
#include "serve/video/gst_support.hpp"
#include "serve/video/rtsp_video_server.hpp"

namespace echoslice::daemon {

namespace {

using video::child;
using video::ElementPtr;
using video::launch;
using video::play;
using Clock = std::chrono::steady_clock;
constexpr GstClockTime kX264PtsOffset = GST_SECOND * 60 * 60 * 1000;

// The elements the pipelines need, each with the Debian package that brings it.
void require_elements(bool rtsp, bool hls) {
  struct Needed {
    const char* element;
    const char* package;
    bool needed;
  };
  const Needed needed[] = {
      {"appsrc", "gstreamer1.0-plugins-base", true},
      {"appsink", "gstreamer1.0-plugins-base", true},
      {"videoconvert", "gstreamer1.0-plugins-base", true},
      {"videoscale", "gstreamer1.0-plugins-base", true},
      {"x264enc", "gstreamer1.0-plugins-ugly", true},
      {"h264parse", "gstreamer1.0-plugins-bad", true},
      {"rtph264pay", "gstreamer1.0-plugins-good", rtsp},
      {"hlssink2", "gstreamer1.0-plugins-bad", hls},
  };
  for (const Needed& n : needed) {
    if (!n.needed) continue;
    GstElementFactory* factory = gst_element_factory_find(n.element);
    if (!factory) {
      throw std::runtime_error(fmt::format(
          "video: the GStreamer element {} is missing (Debian package {})", n.element, n.package));
    }
    gst_object_unref(factory);
  }
}

}  // namespace

struct VideoStreamer::Impl {
  VideoConfig config;
  LatestFrame& frames;
  double rate_hz;
  std::uint32_t width = 0, height = 0;  // the video's, from the first frame
  std::uint32_t x264_kbps = 0;          // the cap less what the metadata takes

  ElementPtr encoder;  // appsrc → x264enc → h264parse → appsink
  GstElement* frames_in = nullptr;
  GstElement* x264 = nullptr;
  ElementPtr hls;  // appsrc → h264parse → hlssink2
  GstElement* hls_in = nullptr;

  std::unique_ptr<video::RtspVideoServer> rtsp;

  mutable std::mutex mutex;                                                   // what follows
  std::map<GstClockTime, std::pair<std::string, Clock::time_point>> pending;  // pts → metadata
  VideoStatus counters;
  bool want_keyframe = false;

  std::thread pump;
  std::mutex pump_mutex;
  std::condition_variable pump_wake;
  bool stopping = false;
  bool stopped = false;

  Impl(const VideoConfig& c, LatestFrame& f, double rate) : config(c), frames(f), rate_hz(rate) {}

  // What can fail at start-up, before a frame exists: the elements, the HLS folder and
  // pipeline, the RTSP port. The encoder follows the first frame (its size is the video's).
  void start() {
    video::init_gstreamer();
    require_elements(config.rtsp, !config.hls_directory.empty());
    // The outputs' caps name no size: h264parse reads it from the stream's SPS.
    const std::string h264_caps = "video/x-h264,stream-format=byte-stream,alignment=au";
    if (!config.hls_directory.empty()) {
      std::error_code ec;
      std::filesystem::create_directories(config.hls_directory, ec);
      if (ec) {
        throw std::runtime_error(fmt::format("output.hls: cannot make {}: {}",
                                             config.hls_directory.string(), ec.message()));
      }
      const auto target = static_cast<int>(std::ceil(config.keyframe_interval_s));
      hls = launch(
          fmt::format("appsrc name=units is-live=true format=time do-timestamp=true max-buffers=16 "
                      "leaky-type=downstream caps=\"{}\" ! h264parse ! "
                      "hlssink2 location=\"{}\" playlist-location=\"{}\" target-duration={} "
                      "playlist-length=6 max-files=12 send-keyframe-requests=false",
                      h264_caps, (config.hls_directory / "segment%05d.ts").string(),
                      (config.hls_directory / "live.m3u8").string(), std::max(1, target)));
      hls_in = video::child(hls.get(), "units");
      video::play(hls.get(), "HLS");
    }
    if (config.rtsp) {
      rtsp =
          std::make_unique<video::RtspVideoServer>(config.rtsp_address, config.rtsp_port, [this] {
            std::lock_guard lock(mutex);
            want_keyframe = true;  // a new client need not wait for the next one
          });
    }
    std::lock_guard lock(mutex);
    counters.rtsp_url = rtsp ? rtsp->url() : std::string();
    counters.hls_directory = config.hls_directory;
    counters.rate_hz = rate_hz;
    counters.bitrate_kbps = config.bitrate_kbps;
  }

  // On the pump thread, at the first frame.
  bool build_encoder(const Frame& first) {
    width = first.image.width & ~1u;  // 4:2:0 wants even sides
    height = first.image.height & ~1u;
    const int fps = std::max(1, static_cast<int>(std::lround(rate_hz)));
    const auto keyframe_every =
        static_cast<int>(std::max(1.0, std::round(config.keyframe_interval_s * rate_hz)));
    // The cap covers the metadata too: x264 gets what the SEI messages leave (the first
    // frame's record, with a quarter more for longer numbers and quality records later).
    const double sei_kbps = 1.25 * 8.0 *
                            static_cast<double>(video_metadata_json(first, false).size() + 24) *
                            rate_hz / 1000.0;
    x264_kbps = static_cast<std::uint32_t>(
        std::max(16.0, static_cast<double>(config.bitrate_kbps) - std::ceil(sei_kbps)));
    try {
      encoder = video::launch(fmt::format(
          "appsrc name=frames is-live=true format=time max-buffers=2 leaky-type=downstream "
          "caps=video/x-raw,format=RGBA,width={0},height={1},framerate={2}/1 ! videoconvert ! "
          "videoscale ! video/x-raw,format=I420,width={0},height={1} ! "
          // One thread, one slice a picture: with x264's sliced threads (two slices at 768 × 406)
          // ffmpeg reported corrupt pictures from the RTSP stream, never from HLS.
          "x264enc name=x264 tune=zerolatency speed-preset=veryfast threads=1 bitrate={3} "
          "key-int-max={4} ! video/x-h264,profile=high ! h264parse ! "
          "video/x-h264,stream-format=byte-stream,alignment=au ! "
          "appsink name=units sync=false max-buffers=8 drop=true",
          width, height, fps, x264_kbps, keyframe_every));
      frames_in = video::child(encoder.get(), "frames");
      x264 = video::child(encoder.get(), "x264");
      GstElement* units = video::child(encoder.get(), "units");
      GstAppSinkCallbacks callbacks{};
      callbacks.new_sample = [](GstAppSink* sink, gpointer self) {
        static_cast<Impl*>(self)->encoded(sink);
        return GST_FLOW_OK;
      };
      gst_app_sink_set_callbacks(GST_APP_SINK(units), &callbacks, this, nullptr);
      gst_object_unref(units);
      video::play(encoder.get(), "encoder");
    } catch (const std::exception& error) {
      spdlog::error("{}; no video", error.what());
      return false;
    }
    spdlog::info(
        "video: {}×{} H.264 at {:g} pictures/s, {} kbit/s ({} for the pictures, the rest for "
        "their metadata){}{}",
        width, height, rate_hz, config.bitrate_kbps, x264_kbps,
        rtsp ? ", " + rtsp->url() : std::string(),
        config.hls_directory.empty() ? std::string() : ", HLS in " + config.hls_directory.string());
    return true;
  }

  // On the encoder's streaming thread: one picture's access unit, with its SEI, to every output.
  void encoded(GstAppSink* sink) {
    GstSample* sample = gst_app_sink_pull_sample(sink);
    if (!sample) return;
    GstBuffer* buffer = gst_sample_get_buffer(sample);
    GstMapInfo map;
    if (!buffer || !gst_buffer_map(buffer, &map, GST_MAP_READ)) {
      gst_sample_unref(sample);
      return;
    }
    const GstClockTime pts = GST_BUFFER_PTS(buffer);
    std::string metadata;
    Clock::time_point pushed{};
    {
      std::lock_guard lock(mutex);
      // x264enc shifts every timestamp by 1000 hours (its minimum PTS, so that no DTS is
      // negative); a picture is found by its own PTS, shifted or not.
      auto at = pending.find(pts);
      if (at == pending.end() && pts >= kX264PtsOffset) at = pending.find(pts - kX264PtsOffset);
      if (at != pending.end()) {
        metadata = std::move(at->second.first);
        pushed = at->second.second;
      }
      if (at != pending.end()) pending.erase(pending.begin(), std::next(at));
    }
    std::vector<std::uint8_t> unit(map.data, map.data + map.size);
    const bool key = !GST_BUFFER_FLAG_IS_SET(buffer, GST_BUFFER_FLAG_DELTA_UNIT);
    gst_buffer_unmap(buffer, &map);
    gst_sample_unref(sample);
    if (!metadata.empty()) {
      const auto* bytes = reinterpret_cast<const std::uint8_t*>(metadata.data());
      unit = with_sei(
          unit, sei_user_data_unregistered(kFrameMetadataUuid, std::span(bytes, metadata.size())));
    }
    {
      std::lock_guard lock(mutex);
      ++counters.pictures;
      counters.bytes += unit.size();
      if (pushed != Clock::time_point{}) {
        counters.last_encode_ms =
            std::chrono::duration<double, std::milli>(Clock::now() - pushed).count();
      }
    }
    if (hls_in) video::push_unit(hls_in, unit, key);
    if (rtsp) rtsp->push(unit, key);
  }

  // The constant-rate pump: picture k at k / rate seconds, the newest frame, or the last one
  // again.
  void run_pump() {
    const auto period = std::chrono::duration<double>(1.0 / rate_hz);
    std::shared_ptr<const Frame> shown;
    for (;;) {  // the first frame
      std::shared_ptr<const Frame> first = frames.wait_newer(0, std::chrono::milliseconds(100));
      {
        std::lock_guard lock(pump_mutex);
        if (stopping) return;
      }
      if (!first) continue;
      if (!build_encoder(*first)) return;
      break;
    }
    const auto start = Clock::now();
    for (std::uint64_t k = 0;; ++k) {
      {
        std::unique_lock lock(pump_mutex);
        const auto due = start + std::chrono::duration_cast<Clock::duration>(period * k);
        if (pump_wake.wait_until(lock, due, [this] { return stopping; })) return;
      }
      std::shared_ptr<const Frame> latest = frames.latest();
      if (!latest) continue;
      const bool repeat = shown && latest->number == shown->number;
      shown = latest;
      push_picture(*shown, repeat,
                   static_cast<GstClockTime>(static_cast<double>(k) * 1e9 / rate_hz));
    }
  }

  void push_picture(const Frame& frame, bool repeat, GstClockTime pts) {
    // A frame of the video's size, give or take the odd row or column 4:2:0 leaves out, is
    // cropped to it (scaling by a row would blur every row); any other is scaled to it below.
    const bool crop = (frame.image.width & ~1u) == width && (frame.image.height & ~1u) == height;
    const std::uint32_t w = crop ? width : frame.image.width;
    const std::uint32_t h = crop ? height : frame.image.height;
    const std::size_t row = std::size_t{w} * 4;
    const std::size_t stride = std::size_t{frame.image.width} * 4;
    GstBuffer* buffer = gst_buffer_new_allocate(nullptr, row * h, nullptr);
    if (row == stride) {  // whole rows: one copy (only an odd column is cropped row by row)
      gst_buffer_fill(buffer, 0, frame.image.pixels.data(), row * h);
    } else {
      for (std::uint32_t y = 0; y < h; ++y) {
        gst_buffer_fill(buffer, y * row, frame.image.pixels.data() + y * stride, row);
      }
    }
    GST_BUFFER_PTS(buffer) = pts;
    GST_BUFFER_DURATION(buffer) = static_cast<GstClockTime>(1e9 / rate_hz);
    bool keyframe = false;
    {
      std::lock_guard lock(mutex);
      pending[pts] = {video_metadata_json(frame, repeat), Clock::now()};
      while (pending.size() > 64) pending.erase(pending.begin());  // the encoder dropped them
      if (repeat) ++counters.repeated;
      keyframe = std::exchange(want_keyframe, false);
    }
    if (keyframe) {
      GstPad* pad = gst_element_get_static_pad(x264, "src");
      gst_pad_send_event(pad,
                         gst_video_event_new_upstream_force_key_unit(GST_CLOCK_TIME_NONE, TRUE, 0));
      gst_object_unref(pad);
    }
    GstCaps* caps = gst_caps_new_simple(
        "video/x-raw", "format", G_TYPE_STRING, "RGBA", "width", G_TYPE_INT, static_cast<int>(w),
        "height", G_TYPE_INT, static_cast<int>(h), "framerate", GST_TYPE_FRACTION,
        std::max(1, static_cast<int>(std::lround(rate_hz))), 1, nullptr);
    gst_app_src_set_caps(GST_APP_SRC(frames_in), caps);  // a no-op while the size holds
    gst_caps_unref(caps);
    (void)gst_app_src_push_buffer(GST_APP_SRC(frames_in), buffer);
  }

  void stop() {
    {
      std::lock_guard lock(pump_mutex);
      if (stopped) return;
      stopped = true;
      stopping = true;
    }
    pump_wake.notify_all();
    if (pump.joinable()) pump.join();
    if (encoder) gst_element_set_state(encoder.get(), GST_STATE_NULL);
    if (hls) {
      // The playlist's last segment closed: EOS through hlssink2 before it stops.
      gst_app_src_end_of_stream(GST_APP_SRC(hls_in));
      GstBus* bus = gst_element_get_bus(hls.get());
      GstMessage* message = gst_bus_timed_pop_filtered(
          bus, 2 * GST_SECOND, static_cast<GstMessageType>(GST_MESSAGE_EOS | GST_MESSAGE_ERROR));
      if (message) gst_message_unref(message);
      gst_object_unref(bus);
      gst_element_set_state(hls.get(), GST_STATE_NULL);
    }
    if (rtsp) rtsp->stop();
    std::lock_guard lock(mutex);
    if (frames_in) gst_object_unref(frames_in);
    if (x264) gst_object_unref(x264);
    if (hls_in) gst_object_unref(hls_in);
    frames_in = x264 = hls_in = nullptr;
  }
};

VideoStreamer::VideoStreamer(const VideoConfig& config, LatestFrame& frames, double rate_hz)
    : impl_(std::make_unique<Impl>(config, frames, rate_hz)) {
  try {
    impl_->start();
  } catch (...) {
    impl_->stop();
    throw;
  }
  impl_->pump = std::thread([impl = impl_.get()] { impl->run_pump(); });
}

VideoStreamer::~VideoStreamer() { stop(); }

void VideoStreamer::stop() { impl_->stop(); }

VideoStatus VideoStreamer::status() const {
  VideoStatus status;
  {
    std::lock_guard lock(impl_->mutex);
    status = impl_->counters;
  }
  if (impl_->rtsp) {
    status.rtsp_clients = impl_->rtsp->clients();
    status.rtsp_clients_total = impl_->rtsp->clients_total();
  }
  return status;
}

}  // namespace echoslice::daemon
