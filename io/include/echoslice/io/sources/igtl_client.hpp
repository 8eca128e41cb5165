#pragma once
// An OpenIGTLink client source of scans (docs/protocol.md, "OpenIGTLink"): connects to a
// PlusServer-compatible server, takes IMAGE messages (2D, u8/u16/f32) and, optionally, the
// TRANSFORM messages that pose them; valid scans go to a ScanQueue, rejections are counted by
// reason and reported. It reconnects, at an interval, when the server is not up yet or the
// connection drops. A full queue holds the IO thread, and through TCP the server (no scan is
// dropped here); stop() closes the queue to release it.

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "echoslice/io/core/scan.hpp"
#include "echoslice/io/core/scan_queue.hpp"
#include "echoslice/io/core/scan_validator.hpp"
#include "echoslice/io/sources/scan_source.hpp"
#include "echoslice/io/wire/wire_protocol.hpp"

namespace echoslice::io {

struct IgtlClientOptions {
  std::string host = "127.0.0.1";
  std::uint16_t port = 18944;  // PlusServer's default
  // IMAGE messages of this device name are read; empty: every IMAGE message.
  std::string image_device = "Image_Reference";
  // Empty: each IMAGE message's own matrix is the pose. Otherwise the pose is the newest
  // TRANSFORM of this device name (e.g. "ImageToReference": image pixels → reference mm, the
  // pixel scale in it) stamped at or before the image, and the IMAGE matrix is ignored.
  std::string transform_device;
  // A transform older than this (image time − transform time) does not pose an image.
  double max_transform_age_s = 1.0;
  std::chrono::milliseconds reconnect_interval{1000};
  // Largest message body accepted (at most 2 GiB, the library's int sizes); a larger one is not
  // trusted and the connection is dropped.
  std::uint32_t max_message_bytes = 256u << 20;
  ValidationLimits limits;
  // IMAGE messages carry no clip rectangle; the calibration's, when given, goes on every scan.
  std::optional<PixelRect> valid_extent;
  // IMAGE messages say nothing of what acquired them: this goes on every scan (source.modality).
  // PlusServer streams ultrasound; their intensities are not dB.
  Modality modality = Modality::Ultrasound;
};

class IgtlScanClient final : public ScanSource {
 public:
  // Starts the IO thread, which connects (and reconnects) on its own: a server that is not up
  // yet is not an error.
  IgtlScanClient(IgtlClientOptions options, ScanQueue& queue,
                 std::function<void(const Rejected&)> on_rejected = {});
  ~IgtlScanClient();  // stops and joins the IO thread
  IgtlScanClient(const IgtlScanClient&) = delete;
  IgtlScanClient& operator=(const IgtlScanClient&) = delete;

  // "igtl client 127.0.0.1:18944 image Image_Reference [pose ImageToReference]"
  std::string description() const override;
  const SourceCounters& counters() const override;
  void stop() override;

  bool connected() const;
  // For /status: "connecting to host:port" or "connected to host:port".
  std::string state() const;
  // The last connection failure or rejection, empty while there has been none.
  std::string last_error() const;
  // Messages passed over without a rejection: other types (STATUS, STRING, POSITION, ...),
  // IMAGE and TRANSFORM messages of other device names.
  std::uint64_t messages_skipped() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace echoslice::io
