#include "echoslice/daemon/serve/encoded_frames.hpp"

#include <chrono>

#include <spdlog/spdlog.h>

#include "echoslice/daemon/serve/frame_encoder.hpp"

namespace echoslice::daemon {

EncodedFrames::EncodedFrames(LatestFrame& frames, ImageFormat format, int jpeg_quality)
    : frames_(frames), format_(format), jpeg_quality_(jpeg_quality), worker_([this] { work(); }) {}

EncodedFrames::~EncodedFrames() { stop(); }

void EncodedFrames::stop() {
  std::vector<std::pair<std::uint64_t, Handler>> dropped;
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
    dropped.swap(waiting_);
  }
  wanted_.notify_all();
  if (worker_.joinable()) worker_.join();
  // `dropped` ends here, outside the lock: a handler may own what calls back into this.
}

void EncodedFrames::async_newer(std::uint64_t after, Handler handler) {
  std::shared_ptr<const EncodedFrame> ready;
  {
    std::lock_guard lock(mutex_);
    if (stopping_) return;
    if (newest_ && newest_->number > after) {
      ready = newest_;
    } else {
      waiting_.emplace_back(after, std::move(handler));
    }
  }
  if (ready) {
    handler(std::move(ready));
  } else {
    wanted_.notify_one();
  }
}

void EncodedFrames::async_latest(Handler handler) {
  const auto latest = frames_.latest();
  if (!latest) {
    handler(nullptr);
    return;
  }
  async_newer(latest->number - 1, std::move(handler));
}

void EncodedFrames::work() {
  for (;;) {
    std::uint64_t after = 0;
    {
      std::unique_lock lock(mutex_);
      wanted_.wait(lock, [&] { return stopping_ || !waiting_.empty(); });
      if (stopping_) return;
      after = done_up_to_;
    }
    // Bounded, to see a stop; a waiter for a frame not rendered yet waits here.
    const auto frame = frames_.wait_newer(after, std::chrono::milliseconds(100));
    if (!frame) continue;
    const auto begin = std::chrono::steady_clock::now();
    io::Result<std::string> bytes =
        format_ == ImageFormat::Jpeg ? encode_jpeg(frame->image, jpeg_quality_)
        : format_ == ImageFormat::Png
            ? encode_png(frame->image)
            : io::Result<std::string>(
                  std::string(frame->image.pixels.begin(), frame->image.pixels.end()));
    std::shared_ptr<EncodedFrame> encoded;
    if (bytes) {
      encoded = std::make_shared<EncodedFrame>();
      encoded->number = frame->number;
      encoded->width = frame->image.width;
      encoded->height = frame->image.height;
      encoded->oldest_scan_time_s = frame->oldest_scan_time_s;
      encoded->newest_scan_time_s = frame->newest_scan_time_s;
      encoded->settings_version = frame->settings_version;
      encoded->scans = frame->scans;
      encoded->schools_json = frame->schools_json;
      encoded->school_events_json = frame->school_events_json;
      encoded->quality = frame->quality;
      encoded->bytes = std::move(bytes).value();
      encoded->encode_ms =
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - begin)
              .count();
    } else {
      spdlog::error("frame {}: {}", frame->number, bytes.error().message);
    }
    std::vector<std::pair<std::uint64_t, Handler>> served;
    {
      std::lock_guard lock(mutex_);
      done_up_to_ = frame->number;
      if (encoded) {
        newest_ = encoded;
        ++encoded_;
      } else {
        ++failed_;
      }
      for (auto it = waiting_.begin(); it != waiting_.end();) {
        if (it->first < frame->number) {
          served.push_back(std::move(*it));
          it = waiting_.erase(it);
        } else {
          ++it;
        }
      }
    }
    for (auto& [number, handler] : served) handler(encoded);
  }
}

std::uint64_t EncodedFrames::encoded() const {
  std::lock_guard lock(mutex_);
  return encoded_;
}

std::uint64_t EncodedFrames::failed() const {
  std::lock_guard lock(mutex_);
  return failed_;
}

double EncodedFrames::last_encode_ms() const {
  std::lock_guard lock(mutex_);
  return newest_ ? newest_->encode_ms : 0.0;
}

}  // namespace echoslice::daemon
