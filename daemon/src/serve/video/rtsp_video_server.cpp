#include "serve/video/rtsp_video_server.hpp"

#include <algorithm>
#include <stdexcept>
#include <utility>

#include <fmt/format.h>

#include "serve/video/gst_support.hpp"

namespace echoslice::daemon::video {

RtspVideoServer::RtspVideoServer(const std::string& address, std::uint16_t port,
                                 std::function<void()> stream_started)
    : stream_started_(std::move(stream_started)) {
  context_ = g_main_context_new();
  loop_ = g_main_loop_new(context_, FALSE);
  server_ = gst_rtsp_server_new();
  gst_rtsp_server_set_address(server_, address.c_str());
  gst_rtsp_server_set_service(server_, std::to_string(port).c_str());
  GstRTSPMountPoints* mounts = gst_rtsp_server_get_mount_points(server_);
  GstRTSPMediaFactory* factory = gst_rtsp_media_factory_new();
  // The caps name no size: h264parse reads it from the stream's SPS. SPS and PPS go with
  // every keyframe (config-interval -1), so a client may join at any one.
  gst_rtsp_media_factory_set_launch(
      factory,
      "( appsrc name=units is-live=true format=time do-timestamp=true max-buffers=16 "
      "leaky-type=downstream caps=video/x-h264,stream-format=byte-stream,alignment=au ! "
      "h264parse ! rtph264pay name=pay0 pt=96 config-interval=-1 )");
  gst_rtsp_media_factory_set_shared(factory, TRUE);
  g_signal_connect(factory, "media-configure",
                   G_CALLBACK(+[](GstRTSPMediaFactory*, GstRTSPMedia* media, gpointer self) {
                     static_cast<RtspVideoServer*>(self)->media_configured(media);
                   }),
                   this);
  gst_rtsp_mount_points_add_factory(mounts, "/live", factory);  // takes the factory
  g_object_unref(mounts);
  g_signal_connect(server_, "client-connected",
                   G_CALLBACK(+[](GstRTSPServer*, GstRTSPClient* client, gpointer data) {
                     auto* self = static_cast<RtspVideoServer*>(data);
                     {
                       std::lock_guard lock(self->mutex_);
                       ++self->clients_;
                       ++self->clients_total_;
                     }
                     g_signal_connect(client, "closed",
                                      G_CALLBACK(+[](GstRTSPClient*, gpointer closing) {
                                        auto* server = static_cast<RtspVideoServer*>(closing);
                                        std::lock_guard lock(server->mutex_);
                                        if (server->clients_ > 0) --server->clients_;
                                      }),
                                      self);
                   }),
                   this);
  source_ = gst_rtsp_server_attach(server_, context_);
  if (source_ == 0) {
    g_object_unref(server_);
    g_main_loop_unref(loop_);
    g_main_context_unref(context_);
    throw std::runtime_error(
        fmt::format("output.rtsp: cannot listen on {}:{} (in use?)", address, port));
  }
  const std::string host = address.find(':') == std::string::npos ? address : "[" + address + "]";
  url_ = fmt::format("rtsp://{}:{}/live", host, gst_rtsp_server_get_bound_port(server_));
  thread_ = std::thread([this] {
    g_main_context_push_thread_default(context_);
    g_main_loop_run(loop_);
    g_main_context_pop_thread_default(context_);
  });
}

RtspVideoServer::~RtspVideoServer() { stop(); }

// The shared media's appsrc joins the outputs until the media is unprepared.
void RtspVideoServer::media_configured(GstRTSPMedia* media) {
  GstElement* bin = gst_rtsp_media_get_element(media);
  GstElement* input = gst_bin_get_by_name_recurse_up(GST_BIN(bin), "units");
  gst_object_unref(bin);
  if (!input) return;
  using Gone = std::pair<RtspVideoServer*, GstElement*>;
  g_signal_connect_data(
      media, "unprepared", G_CALLBACK(+[](GstRTSPMedia*, gpointer data) {
        auto* gone = static_cast<Gone*>(data);
        gone->first->media_gone(gone->second);
      }),
      new Gone(this, input), [](gpointer data, GClosure*) { delete static_cast<Gone*>(data); },
      GConnectFlags{});
  {
    std::lock_guard lock(mutex_);
    inputs_.push_back(input);
  }
  if (stream_started_) stream_started_();
}

void RtspVideoServer::media_gone(GstElement* input) {
  std::lock_guard lock(mutex_);
  const auto at = std::find(inputs_.begin(), inputs_.end(), input);
  if (at == inputs_.end()) return;
  inputs_.erase(at);
  gst_object_unref(input);
}

void RtspVideoServer::push(const std::vector<std::uint8_t>& unit, bool key) {
  std::vector<GstElement*> inputs;
  {
    std::lock_guard lock(mutex_);
    inputs = inputs_;
    for (GstElement* e : inputs) gst_object_ref(e);
  }
  for (GstElement* e : inputs) {
    push_unit(e, unit, key);
    gst_object_unref(e);
  }
}

void RtspVideoServer::stop() {
  {
    std::lock_guard lock(mutex_);
    if (stopped_) return;
    stopped_ = true;
  }
  GstRTSPSessionPool* pool = gst_rtsp_server_get_session_pool(server_);
  gst_rtsp_session_pool_cleanup(pool);
  g_object_unref(pool);
  gst_rtsp_server_client_filter(
      server_, [](GstRTSPServer*, GstRTSPClient*, gpointer) { return GST_RTSP_FILTER_REMOVE; },
      nullptr);
  g_main_loop_quit(loop_);
  if (thread_.joinable()) thread_.join();
  if (GSource* source = g_main_context_find_source_by_id(context_, source_)) {
    g_source_destroy(source);
  }
  g_object_unref(server_);
  g_main_loop_unref(loop_);
  g_main_context_unref(context_);
  std::lock_guard lock(mutex_);
  for (GstElement* e : inputs_) gst_object_unref(e);
  inputs_.clear();
}

std::uint32_t RtspVideoServer::clients() const {
  std::lock_guard lock(mutex_);
  return clients_;
}

std::uint64_t RtspVideoServer::clients_total() const {
  std::lock_guard lock(mutex_);
  return clients_total_;
}

}  // namespace echoslice::daemon::video
