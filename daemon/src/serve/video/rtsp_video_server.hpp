#pragma once
// rtsp://ADDRESS:PORT/live through GStreamer's RTSP server, on its own GLib main loop thread:
// one shared stream (appsrc → h264parse → rtph264pay) for every client, built when the first
// connects and ended with the last. The encoder's access units are pushed into it as they come.

#include <cstdint>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <gst/gst.h>
#include <gst/rtsp-server/rtsp-server.h>

namespace echoslice::daemon::video {

class RtspVideoServer {
 public:
  // Listens (port 0: any free one). `stream_started` runs (on the server's thread) when a
  // stream is built for a first client: it wants a keyframe at once. Throws
  // std::runtime_error when it cannot listen.
  RtspVideoServer(const std::string& address, std::uint16_t port,
                  std::function<void()> stream_started);
  ~RtspVideoServer();  // stops
  RtspVideoServer(const RtspVideoServer&) = delete;
  RtspVideoServer& operator=(const RtspVideoServer&) = delete;

  // To the shared stream, if a client has one (any thread).
  void push(const std::vector<std::uint8_t>& unit, bool key);
  // Disconnects every client and ends the loop.
  void stop();

  const std::string& url() const { return url_; }
  std::uint32_t clients() const;
  std::uint64_t clients_total() const;

 private:
  void media_configured(GstRTSPMedia* media);
  void media_gone(GstElement* input);

  std::function<void()> stream_started_;
  GMainContext* context_ = nullptr;
  GMainLoop* loop_ = nullptr;
  GstRTSPServer* server_ = nullptr;
  guint source_ = 0;
  std::thread thread_;
  std::string url_;

  mutable std::mutex mutex_;         // what follows
  std::vector<GstElement*> inputs_;  // the shared media's appsrc while prepared (ref held)
  std::uint32_t clients_ = 0;
  std::uint64_t clients_total_ = 0;
  bool stopped_ = false;
};

}  // namespace echoslice::daemon::video
