#include "serve/video/gst_support.hpp"

#include <mutex>
#include <stdexcept>

#include <fmt/format.h>
#include <gst/app/gstappsrc.h>

namespace echoslice::daemon::video {

void init_gstreamer() {
  static std::once_flag once;
  std::call_once(once, [] { gst_init(nullptr, nullptr); });
}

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
  return element;
}

void play(GstElement* pipeline, const char* what) {
  if (gst_element_set_state(pipeline, GST_STATE_PLAYING) == GST_STATE_CHANGE_FAILURE) {
    throw std::runtime_error(fmt::format("video: the {} pipeline would not start", what));
  }
}

void push_unit(GstElement* appsrc, const std::vector<std::uint8_t>& unit, bool key) {
  GstBuffer* buffer = gst_buffer_new_memdup(unit.data(), unit.size());
  if (!key) GST_BUFFER_FLAG_SET(buffer, GST_BUFFER_FLAG_DELTA_UNIT);
  (void)gst_app_src_push_buffer(GST_APP_SRC(appsrc), buffer);  // takes the buffer
}

}  // namespace echoslice::daemon::video
