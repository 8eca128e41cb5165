// GET /stream.mjpg, the HTTP session's other mode: after the response head, one
// multipart/x-mixed-replace part per frame, each the newest when the client has taken the
// previous one, until the client goes. Apart from http_session.cpp, whose request-answer
// cycle ends when a stream starts.

#include "serve/http/http_session.hpp"

#include <array>
#include <memory>
#include <string_view>
#include <utility>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "echoslice/render/core/frame_quality.hpp"

namespace echoslice::daemon::http_serving {

namespace {

constexpr std::string_view kBoundary = "echosliceframe";
constexpr std::string_view kCrLf = "\r\n";

}  // namespace

void HttpSession::start_stream(unsigned version) {
  streaming_ = true;
  server_.stream_clients.fetch_add(1);
  error_code ignored;
  stream_.socket().set_option(tcp::no_delay(true), ignored);
  stream_head_.emplace(http::status::ok, version);
  stream_head_->set(http::field::server, kServer);
  stream_head_->set(http::field::content_type,
                    fmt::format("multipart/x-mixed-replace; boundary={}", kBoundary));
  stream_head_->set(http::field::cache_control, "no-store");
  stream_head_->keep_alive(false);
  head_writer_.emplace(*stream_head_);
  stream_.expires_after(kWriteTimeout);
  http::async_write_header(stream_, *head_writer_,
                           [self = shared_from_this()](error_code ec, std::size_t) {
                             if (ec) return self->end_stream();
                             self->watch_for_close();
                             self->next_part();
                           });
}

void HttpSession::watch_for_close() {
  stream_.socket().async_read_some(
      asio::buffer(discard_), [self = shared_from_this()](error_code ec, std::size_t) {
        if (!ec) return self->watch_for_close();
        if (self->streaming_) {
          spdlog::info("http {}: stream client went after {} frames", self->peer(), self->parts_);
        }
        self->end_stream();
      });
}

void HttpSession::end_stream() {
  if (streaming_) {
    streaming_ = false;
    server_.stream_clients.fetch_sub(1);
    error_code ignored;
    stream_.socket().close(ignored);
  }
  if (counted_) {
    counted_ = false;
    server_.clients.fetch_sub(1);
  }
}

void HttpSession::next_part() {
  stream_.expires_never();  // waiting for a frame is not the client's delay
  server_.jpeg.async_newer(
      sent_, [self = shared_from_this()](std::shared_ptr<const EncodedFrame> frame) {
        asio::post(self->stream_.get_executor(),
                   [self, frame = std::move(frame)] { self->write_part(frame); });
      });
}

void HttpSession::write_part(std::shared_ptr<const EncodedFrame> frame) {
  if (!streaming_) return;  // the client went while the frame was encoded
  if (!frame) {             // this frame failed to encode (logged): wait for the next
    sent_ = server_.frames.latest() ? server_.frames.latest()->number : sent_;
    return next_part();
  }
  part_ = std::move(frame);
  part_head_ = fmt::format(
      "--{}\r\nContent-Type: image/jpeg\r\nContent-Length: {}\r\nX-Frame-Number: {}\r\n"
      "X-Scan-Time-Range: {:.6f} {:.6f}\r\nX-Frame-Quality: {}\r\n\r\n",
      kBoundary, part_->bytes.size(), part_->number, part_->oldest_scan_time_s,
      part_->newest_scan_time_s, render::quality_header(part_->quality));
  const std::array<asio::const_buffer, 3> buffers = {
      asio::buffer(part_head_), asio::buffer(part_->bytes), asio::buffer(kCrLf)};
  stream_.expires_after(kWriteTimeout);
  asio::async_write(stream_, buffers, [self = shared_from_this()](error_code ec, std::size_t) {
    if (ec) {
      if (self->streaming_) {
        spdlog::info("http {}: stream ended after {} frames ({})", self->peer(), self->parts_,
                     ec == beast::error::timeout ? "the client stopped reading" : ec.message());
      }
      return self->end_stream();
    }
    ++self->parts_;
    self->server_.stream_parts.fetch_add(1);
    self->sent_ = self->part_->number;
    self->part_.reset();
    self->next_part();
  });
}

}  // namespace echoslice::daemon::http_serving
