#pragma once
// The newest frame encoded once (JPEG, PNG, or its raw RGBA bytes) however many clients want it: a
// worker thread encodes the latest frame when someone is waiting for one newer than the last
// encoded, and hands the shared result to every waiter. It never runs on the render thread and
// never waits for a client: a slow client asks again when it is ready and gets the newest.

#include <condition_variable>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "echoslice/daemon/pipeline/latest_frame.hpp"

namespace echoslice::daemon {

// Rgba: the pixels as they are (row 0 at the top), for the raw frame stream.
enum class ImageFormat { Jpeg, Png, Rgba };

struct EncodedFrame {
  std::uint64_t number = 0;
  std::uint32_t width = 0;
  std::uint32_t height = 0;
  double oldest_scan_time_s = 0.0;
  double newest_scan_time_s = 0.0;
  std::uint64_t settings_version = 0;
  std::uint32_t scans = 0;
  std::string schools_json = "[]";  // Frame's
  std::string school_events_json = "[]";
  render::FrameQuality quality;
  std::string bytes;
  double encode_ms = 0.0;
};

class EncodedFrames {
 public:
  // Called on the worker thread (or inline); null when encoding failed or, for
  // async_latest, when no frame was rendered yet. It must not block.
  using Handler = std::function<void(std::shared_ptr<const EncodedFrame>)>;

  EncodedFrames(LatestFrame& frames, ImageFormat format, int jpeg_quality);
  ~EncodedFrames();  // stops
  EncodedFrames(const EncodedFrames&) = delete;
  EncodedFrames& operator=(const EncodedFrames&) = delete;

  // The first encoded frame numbered above `after`, as soon as there is one.
  void async_newer(std::uint64_t after, Handler handler);
  // The newest rendered frame, encoded.
  void async_latest(Handler handler);
  // Ends the worker; pending handlers are dropped without a call.
  void stop();

  std::uint64_t encoded() const;
  std::uint64_t failed() const;
  double last_encode_ms() const;

 private:
  void work();

  LatestFrame& frames_;
  const ImageFormat format_;
  const int jpeg_quality_;
  mutable std::mutex mutex_;
  std::condition_variable wanted_;
  std::shared_ptr<const EncodedFrame> newest_;
  std::uint64_t done_up_to_ = 0;  // frames up to this number were encoded (or failed)
  std::vector<std::pair<std::uint64_t, Handler>> waiting_;
  std::uint64_t encoded_ = 0;
  std::uint64_t failed_ = 0;
  bool stopping_ = false;
  std::thread worker_;
};

}  // namespace echoslice::daemon
