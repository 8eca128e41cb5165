#pragma once
// What the video's GStreamer code shares: owning element pointers, pipelines from a launch
// description, and pushing an encoded access unit into an appsrc. Start-up failures throw
// std::runtime_error with GStreamer's message.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <gst/gst.h>

namespace echoslice::daemon::video {

void init_gstreamer();  // once per process

struct GstDeleter {
  void operator()(gpointer object) const {
    if (object) gst_object_unref(object);
  }
};
using ElementPtr = std::unique_ptr<GstElement, GstDeleter>;

ElementPtr launch(const std::string& description);
GstElement* child(GstElement* bin, const char* name);  // a new reference; throws when absent
void play(GstElement* pipeline, const char* what);

// One H.264 access unit (Annex B) into an appsrc that timestamps it; a delta unit unless
// `key`.
void push_unit(GstElement* appsrc, const std::vector<std::uint8_t>& unit, bool key);

}  // namespace echoslice::daemon::video
