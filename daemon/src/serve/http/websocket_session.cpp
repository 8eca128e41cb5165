// The WebSocket session (GET /ws): frames out as a header and a JPEG message each, commands
// in, replies first and bounded; its handshake, keep-alive pings and idle timeout.

#include "serve/http/websocket_session.hpp"

#include <chrono>
#include <utility>

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <nlohmann/json.hpp>

#include "echoslice/daemon/pipeline/quality_json.hpp"

namespace echoslice::daemon::http_serving {

WebSocketSession::WebSocketSession(HttpServerState& server, tcp::socket socket, tcp::endpoint peer)
    : server_(server),
      ws_(std::move(socket)),
      peer_(peer),
      rate_(server.config.max_requests_per_s) {
  server_.clients.fetch_add(1);
}

WebSocketSession::~WebSocketSession() {
  if (open_) server_.websocket_clients.fetch_sub(1);
  server_.clients.fetch_sub(1);
}

void WebSocketSession::start(http::request<http::string_body> request) {
  authorisation_ = server_.control_refusal(request);
  // A ping after 15 s of silence; nothing from the client (not even the pong) for 30 s
  // closes it: a client gone without a FIN does not hold a session for ever.
  websocket::stream_base::timeout timeouts{};
  timeouts.handshake_timeout = std::chrono::seconds(30);
  timeouts.idle_timeout = std::chrono::seconds(30);
  timeouts.keep_alive_pings = true;
  ws_.set_option(timeouts);
  ws_.set_option(websocket::stream_base::decorator(
      [](websocket::response_type& response) { response.set(http::field::server, kServer); }));
  ws_.read_message_max(kMaxBodyBytes);
  ws_.async_accept(request, [self = shared_from_this()](error_code ec) {
    if (ec) {
      spdlog::info("ws {}: handshake failed: {}", self->peer(), ec.message());
      return;
    }
    self->open_ = true;
    self->server_.websocket_clients.fetch_add(1);
    self->read();
    self->want_frame();
  });
}

void WebSocketSession::read() {
  ws_.async_read(in_, [self = shared_from_this()](error_code ec, std::size_t) {
    if (ec) return self->end(ec);
    std::string command = beast::buffers_to_string(self->in_.data());
    self->in_.consume(self->in_.size());
    self->answer(self->ws_.got_text(), command);
    self->read();
  });
}

void WebSocketSession::answer(bool text, const std::string& command) {
  ControlReply reply;
  if (!text) {
    reply = server_.refused(400, "commands are text messages of JSON");
  } else if (!rate_.allow()) {
    server_.rate_limited.fetch_add(1);
    reply = server_.refused(429, fmt::format("over {} commands a second (http.max_requests_per_s)",
                                             server_.config.max_requests_per_s));
  } else if (authorisation_) {
    reply = server_.refused(authorisation_->http_status,
                            nlohmann::json::parse(authorisation_->body, nullptr, false)
                                .value("error", std::string("refused")));
  } else {
    reply = server_.control(command);
  }
  if (reply.http_status >= 400) {
    spdlog::warn("ws {}: control refused ({}): {}", peer(), reply.http_status, reply.body);
  }
  nlohmann::json message = nlohmann::json::parse(reply.body, nullptr, false);
  if (!message.is_object()) message = {{"ok", false}, {"error", reply.body}};
  message["type"] = "reply";
  message["status"] = reply.http_status;
  if (replies_.size() >= kMaxQueuedReplies) {
    spdlog::warn("ws {}: {} replies unread: closing", peer(), replies_.size());
    return drop();
  }
  replies_.push_back(message.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace));
  pump();
}

void WebSocketSession::want_frame() {
  if (waiting_for_frame_ || !open_) return;
  waiting_for_frame_ = true;
  server_.jpeg.async_newer(sent_,
                           [self = shared_from_this()](std::shared_ptr<const EncodedFrame> frame) {
                             asio::post(self->ws_.get_executor(), [self, frame = std::move(frame)] {
                               self->waiting_for_frame_ = false;
                               if (!frame) {  // failed to encode (logged): the next one
                                 if (const auto latest = self->server_.frames.latest())
                                   self->sent_ = latest->number;
                                 return self->want_frame();
                               }
                               self->next_frame_ = frame;
                               self->pump();
                             });
                           });
}

void WebSocketSession::pump() {
  if (writing_ || !open_) return;
  if (!replies_.empty()) {
    writing_ = true;
    ws_.text(true);
    ws_.async_write(asio::buffer(replies_.front()),
                    [self = shared_from_this()](error_code ec, std::size_t) {
                      self->writing_ = false;
                      if (ec) return self->end(ec);
                      self->replies_.pop_front();
                      self->pump();
                    });
    return;
  }
  if (!next_frame_) return;
  frame_ = std::move(next_frame_);
  frame_header_ =
      nlohmann::json{
          {"type", "frame"},
          {"number", frame_->number},
          {"width", frame_->width},
          {"height", frame_->height},
          {"format", "jpeg"},
          {"bytes", frame_->bytes.size()},
          {"scan_time_range", {frame_->oldest_scan_time_s, frame_->newest_scan_time_s}},
          {"settings_version", frame_->settings_version},
          {"schools", nlohmann::json::parse(frame_->schools_json, nullptr, false)},
          {"school_events", nlohmann::json::parse(frame_->school_events_json, nullptr, false)},
          {"quality", quality_json(frame_->quality)}}
          .dump();
  writing_ = true;
  ws_.text(true);
  ws_.async_write(asio::buffer(frame_header_), [self = shared_from_this()](error_code ec,
                                                                           std::size_t) {
    if (ec) {
      self->writing_ = false;
      return self->end(ec);
    }
    self->ws_.binary(true);
    self->ws_.async_write(asio::buffer(self->frame_->bytes), [self](error_code ec2, std::size_t) {
      self->writing_ = false;
      if (ec2) return self->end(ec2);
      self->sent_ = self->frame_->number;
      self->frame_.reset();
      self->server_.websocket_frames.fetch_add(1);
      ++self->frames_sent_;
      self->want_frame();
      self->pump();
    });
  });
}

void WebSocketSession::drop() {
  if (!open_) return;
  error_code ignored;
  beast::get_lowest_layer(ws_).socket().close(ignored);
  end({});
}

void WebSocketSession::end(error_code ec) {
  if (!open_) return;
  open_ = false;
  server_.websocket_clients.fetch_sub(1);
  if (ec && ec != websocket::error::closed && ec != asio::error::operation_aborted) {
    spdlog::info("ws {}: ended after {} frames ({})", peer(), frames_sent_, ec.message());
  } else {
    spdlog::info("ws {}: closed after {} frames", peer(), frames_sent_);
  }
}

std::string WebSocketSession::peer() const {
  return fmt::format("{}:{}", peer_.address().to_string(), peer_.port());
}

}  // namespace echoslice::daemon::http_serving
