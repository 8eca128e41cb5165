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
#include <gst/rtsp-server/rtsp-server.h>
#include <gst/video/video.h>
#include <spdlog/spdlog.h>

#include "echoslice/daemon/serve/video/h264_sei.hpp"
#include "echoslice/daemon/serve/video/video_metadata.hpp"

namespace echoslice::daemon {

namespace {

using Clock = std::chrono::steady_clock;
constexpr GstClockTime kX264PtsOffset = GST_SECOND * 60 * 60 * 1000;

void init_gstreamer() {
  static std::once_flag once;
  std::call_once(once, [] { gst_init(nullptr, nullptr); });
}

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

struct GstDeleter {
  void operator()(gpointer object) const {
    if (object) gst_object_unref(object);
  }
};
using ElementPtr = std::unique_ptr<GstElement, GstDeleter>;

// gst_parse_launch, throwing with GStreamer's message.
ElementPtr launch(const std::string& description) {
  GError* error = nullptr;
  GstElement* element = gst_parse_launch(description.c_str(), &error);
  if (error) {
    const std::string message = error->message;
    g_error_free(error);
    if (element) gst_object_unref(element);
    throw std::runtime_error("video: cannot build the pipeline \"" + description +
                             "\": " + message);
  }
  return ElementPtr(element);
}

GstElement* child(GstElement* bin, const char* name) {
  GstElement* element = gst_bin_get_by_name(GST_BIN(bin), name);
  if (!element) throw std::runtime_error(fmt::format("video: no element {}", name));
  return element;  // a new reference
}

void play(GstElement* pipeline, const char* what) {
  if (gst_element_set_state(pipeline, GST_STATE_PLAYING) == GST_STATE_CHANGE_FAILURE) {
    throw std::runtime_error(fmt::format("video: the {} pipeline would not start", what));
  }
}

}  // namespace

struct VideoStreamer::Impl {
  VideoConfig config;
  LatestFrame& frames;
  double rate_hz;
  std::uint32_t width = 0, height = 0;  // the video's, from the first frame

  ElementPtr encoder;  // appsrc → x264enc → h264parse → appsink
  GstElement* frames_in = nullptr;
  GstElement* x264 = nullptr;
  ElementPtr hls;  // appsrc → h264parse → hlssink2
  GstElement* hls_in = nullptr;

  // RTSP: its own GLib main context and loop thread; one shared stream for every client.
  GMainContext* rtsp_context = nullptr;
  GMainLoop* rtsp_loop = nullptr;
  GstRTSPServer* rtsp_server = nullptr;
  guint rtsp_source = 0;
  std::thread rtsp_thread;
  std::string rtsp_url;

  mutable std::mutex mutex;              // what follows
  std::vector<GstElement*> rtsp_inputs;  // the shared media's appsrc while prepared (ref held)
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
    init_gstreamer();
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
      hls_in = child(hls.get(), "units");
      play(hls.get(), "HLS");
    }
    if (config.rtsp) start_rtsp(h264_caps);
    std::lock_guard lock(mutex);
    counters.rtsp_url = rtsp_url;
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
    try {
      encoder = launch(fmt::format(
          "appsrc name=frames is-live=true format=time max-buffers=2 leaky-type=downstream "
          "caps=video/x-raw,format=RGBA,width={0},height={1},framerate={2}/1 ! videoconvert ! "
          "videoscale ! video/x-raw,format=I420,width={0},height={1} ! "
          "x264enc name=x264 tune=zerolatency speed-preset=veryfast bitrate={3} "
          "key-int-max={4} ! video/x-h264,profile=high ! h264parse ! "
          "video/x-h264,stream-format=byte-stream,alignment=au ! "
          "appsink name=units sync=false max-buffers=8 drop=true",
          width, height, fps, config.bitrate_kbps, keyframe_every));
      frames_in = child(encoder.get(), "frames");
      x264 = child(encoder.get(), "x264");
      GstElement* units = child(encoder.get(), "units");
      GstAppSinkCallbacks callbacks{};
      callbacks.new_sample = [](GstAppSink* sink, gpointer self) {
        static_cast<Impl*>(self)->encoded(sink);
        return GST_FLOW_OK;
      };
      gst_app_sink_set_callbacks(GST_APP_SINK(units), &callbacks, this, nullptr);
      gst_object_unref(units);
      play(encoder.get(), "encoder");
    } catch (const std::exception& error) {
      spdlog::error("{}; no video", error.what());
      return false;
    }
    spdlog::info(
        "video: {}×{} H.264 at {:g} pictures/s, {} kbit/s{}{}", width, height, rate_hz,
        config.bitrate_kbps, config.rtsp ? ", " + rtsp_url : std::string(),
        config.hls_directory.empty() ? std::string() : ", HLS in " + config.hls_directory.string());
    return true;
  }

  void start_rtsp(const std::string& h264_caps) {
    rtsp_context = g_main_context_new();
    rtsp_loop = g_main_loop_new(rtsp_context, FALSE);
    rtsp_server = gst_rtsp_server_new();
    gst_rtsp_server_set_address(rtsp_server, config.rtsp_address.c_str());
    gst_rtsp_server_set_service(rtsp_server, std::to_string(config.rtsp_port).c_str());
    GstRTSPMountPoints* mounts = gst_rtsp_server_get_mount_points(rtsp_server);
    GstRTSPMediaFactory* factory = gst_rtsp_media_factory_new();
    gst_rtsp_media_factory_set_launch(
        factory, fmt::format("( appsrc name=units is-live=true format=time do-timestamp=true "
                             "max-buffers=16 leaky-type=downstream caps=\"{}\" ! h264parse ! "
                             "rtph264pay name=pay0 pt=96 config-interval=-1 )",
                             h264_caps)
                     .c_str());
    gst_rtsp_media_factory_set_shared(factory, TRUE);
    g_signal_connect(factory, "media-configure",
                     G_CALLBACK(+[](GstRTSPMediaFactory*, GstRTSPMedia* media, gpointer self) {
                       static_cast<Impl*>(self)->media_configured(media);
                     }),
                     this);
    gst_rtsp_mount_points_add_factory(mounts, "/live", factory);  // takes the factory
    g_object_unref(mounts);
    g_signal_connect(rtsp_server, "client-connected",
                     G_CALLBACK(+[](GstRTSPServer*, GstRTSPClient* client, gpointer self) {
                       static_cast<Impl*>(self)->client_connected(client);
                     }),
                     this);
    rtsp_source = gst_rtsp_server_attach(rtsp_server, rtsp_context);
    if (rtsp_source == 0) {
      throw std::runtime_error(fmt::format("output.rtsp: cannot listen on {}:{} (in use?)",
                                           config.rtsp_address, config.rtsp_port));
    }
    const int port = gst_rtsp_server_get_bound_port(rtsp_server);
    const std::string host = config.rtsp_address.find(':') == std::string::npos
                                 ? config.rtsp_address
                                 : "[" + config.rtsp_address + "]";
    rtsp_url = fmt::format("rtsp://{}:{}/live", host, port);
    rtsp_thread = std::thread([this] {
      g_main_context_push_thread_default(rtsp_context);
      g_main_loop_run(rtsp_loop);
      g_main_context_pop_thread_default(rtsp_context);
    });
  }

  // The shared media is built when its first client asks: its appsrc joins the outputs until
  // the media is unprepared, and a keyframe is asked for so that the client need not wait.
  void media_configured(GstRTSPMedia* media) {
    GstElement* bin = gst_rtsp_media_get_element(media);
    GstElement* input = gst_bin_get_by_name_recurse_up(GST_BIN(bin), "units");
    gst_object_unref(bin);
    if (!input) return;
    using Gone = std::pair<Impl*, GstElement*>;
    g_signal_connect_data(
        media, "unprepared", G_CALLBACK(+[](GstRTSPMedia*, gpointer data) {
          auto* gone = static_cast<Gone*>(data);
          gone->first->media_gone(gone->second);
        }),
        new Gone(this, input), [](gpointer data, GClosure*) { delete static_cast<Gone*>(data); },
        GConnectFlags{});
    std::lock_guard lock(mutex);
    rtsp_inputs.push_back(input);
    want_keyframe = true;
  }

  void media_gone(GstElement* input) {
    std::lock_guard lock(mutex);
    const auto at = std::find(rtsp_inputs.begin(), rtsp_inputs.end(), input);
    if (at != rtsp_inputs.end()) {
      rtsp_inputs.erase(at);
      gst_object_unref(input);
    }
  }

  void client_connected(GstRTSPClient* client) {
    {
      std::lock_guard lock(mutex);
      ++counters.rtsp_clients;
      ++counters.rtsp_clients_total;
    }
    g_signal_connect(client, "closed", G_CALLBACK(+[](GstRTSPClient*, gpointer self) {
                       auto* impl = static_cast<Impl*>(self);
                       std::lock_guard lock(impl->mutex);
                       if (impl->counters.rtsp_clients > 0) --impl->counters.rtsp_clients;
                     }),
                     this);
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
    std::vector<GstElement*> outputs;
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
      outputs = rtsp_inputs;
      for (GstElement* e : outputs) gst_object_ref(e);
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
    if (hls_in) push_unit(hls_in, unit, key);
    for (GstElement* e : outputs) {
      push_unit(e, unit, key);
      gst_object_unref(e);
    }
  }

  static void push_unit(GstElement* input, const std::vector<std::uint8_t>& unit, bool key) {
    GstBuffer* out = gst_buffer_new_memdup(unit.data(), unit.size());
    if (!key) GST_BUFFER_FLAG_SET(out, GST_BUFFER_FLAG_DELTA_UNIT);
    (void)gst_app_src_push_buffer(GST_APP_SRC(input), out);  // takes the buffer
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
    const std::size_t row = std::size_t{frame.image.width} * 4;
    GstBuffer* buffer = gst_buffer_new_allocate(nullptr, row * frame.image.height, nullptr);
    gst_buffer_fill(buffer, 0, frame.image.pixels.data(), row * frame.image.height);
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
    GstCaps* caps =
        gst_caps_new_simple("video/x-raw", "format", G_TYPE_STRING, "RGBA", "width", G_TYPE_INT,
                            static_cast<int>(frame.image.width), "height", G_TYPE_INT,
                            static_cast<int>(frame.image.height), "framerate", GST_TYPE_FRACTION,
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
    if (rtsp_server) {
      // Every client closed, then the loop ended (on its own thread's context).
      GstRTSPSessionPool* pool = gst_rtsp_server_get_session_pool(rtsp_server);
      gst_rtsp_session_pool_cleanup(pool);
      g_object_unref(pool);
      gst_rtsp_server_client_filter(
          rtsp_server,
          [](GstRTSPServer*, GstRTSPClient*, gpointer) { return GST_RTSP_FILTER_REMOVE; }, nullptr);
      g_main_loop_quit(rtsp_loop);
      if (rtsp_thread.joinable()) rtsp_thread.join();
      GSource* source = g_main_context_find_source_by_id(rtsp_context, rtsp_source);
      if (source) g_source_destroy(source);
      g_object_unref(rtsp_server);
      rtsp_server = nullptr;
      g_main_loop_unref(rtsp_loop);
      g_main_context_unref(rtsp_context);
    }
    std::lock_guard lock(mutex);
    for (GstElement* e : rtsp_inputs) gst_object_unref(e);
    rtsp_inputs.clear();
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
  std::lock_guard lock(impl_->mutex);
  return impl_->counters;
}

}  // namespace echoslice::daemon
