#pragma once
// A blocking client of the daemon's raw frame stream (docs/protocol.md, "Raw frame stream"):
// connect, take the hello, optionally choose the pixel format, then read frames. Every call
// returns within its deadline. Bytes that break the protocol close the connection (the
// document's rule: a reader gives up on anything else); a deadline passed while waiting for a
// frame that has not begun leaves it open, so a caller may wait again.

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "echoslice/client/client_result.hpp"
#include "echoslice/client/frame_stream_messages.hpp"

namespace echoslice::client {

struct FrameStreamOptions {
  std::chrono::milliseconds deadline{10000};  // per call: connect + hello, a frame, a command
  std::uint64_t max_payload_bytes = std::uint64_t{256} << 20;
};

struct StreamFrame {
  FrameHeader header;
  std::vector<std::uint8_t> payload;  // the JPEG file, or the RGBA8 pixels
};

class FrameStreamReader {
 public:
  // Connects and reads the hello; a refusal ("ESLE": too many clients) is Errc::server_error
  // with the server's text.
  static Result<FrameStreamReader> connect(const std::string& host, std::uint16_t port,
                                           const FrameStreamOptions& options = {});
  FrameStreamReader(FrameStreamReader&&) noexcept;
  FrameStreamReader& operator=(FrameStreamReader&&) noexcept;
  ~FrameStreamReader();

  const Hello& hello() const;
  // Frames the server takes after it read this come in `format` (one already on its way
  // finishes in the old one: each header says its format).
  Status choose_format(PixelFormat format);
  // The next frame; its payload into `payload` (resized, its capacity reused).
  Result<FrameHeader> next_frame(std::vector<std::uint8_t>& payload);
  Result<StreamFrame> next_frame();

  bool is_open() const;
  void close();
  std::uint64_t bytes_read() const;  // from the socket, the hello included
  const std::string& peer() const;   // "HOST:PORT"

 private:
  struct Impl;
  explicit FrameStreamReader(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace echoslice::client
