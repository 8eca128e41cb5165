// The HTTP session's connection and routes: reading a request within its limits and
// timeouts, the rate limit, /health, /status, /metrics, the frames as PNG or JPEG, POST
// /control (token and loopback checks), the viewer's files; answers written one at a time,
// then the next request or the close and drain. The MJPEG stream is http_session_mjpeg.cpp.

#include "serve/http/http_session.hpp"

#include <algorithm>
#include <fstream>
#include <iterator>
#include <memory>
#include <string>
#include <string_view>
#include <utility>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "echoslice/render/core/frame_quality.hpp"

#include "echoslice/daemon/pipeline/daemon_status.hpp"
#include "serve/http/websocket_session.hpp"
#include "serve/web_assets.hpp"

namespace echoslice::daemon::http_serving {

HttpSession::HttpSession(HttpServerState& server, tcp::socket socket, bool counted)
    : server_(server),
      stream_(std::move(socket)),
      counted_(counted),
      refusing_(!counted),
      rate_(server.config.max_requests_per_s) {
  if (counted_) server_.clients.fetch_add(1);
  if (refusing_) server_.refusing.fetch_add(1);
  error_code ec;
  peer_ = stream_.socket().remote_endpoint(ec);
}

HttpSession::~HttpSession() {
  end_stream();
  if (refusing_) server_.refusing.fetch_sub(1);
}

void HttpSession::start() {
  asio::dispatch(stream_.get_executor(),
                 beast::bind_front_handler(&HttpSession::read_request, shared_from_this()));
}

void HttpSession::refuse() {
  asio::dispatch(stream_.get_executor(), [self = shared_from_this()] {
    self->send_text(
        http::status::service_unavailable,
        fmt::format("too many clients (http.max_clients = {})\n", self->server_.config.max_clients),
        11, false);
  });
}

void HttpSession::read_request() {
  parser_.emplace();
  parser_->header_limit(kMaxHeaderBytes);
  parser_->body_limit(kMaxBodyBytes);
  stream_.expires_after(kRequestTimeout);
  http::async_read(stream_, buffer_, *parser_,
                   beast::bind_front_handler(&HttpSession::on_read, shared_from_this()));
}

void HttpSession::on_read(error_code ec, std::size_t) {
  if (ec == http::error::end_of_stream || ec == asio::error::operation_aborted ||
      ec == asio::error::connection_reset) {
    return close();
  }
  if (ec == beast::error::timeout) {
    spdlog::debug("http {}: no complete request within {} s", peer(), kRequestTimeout.count());
    return;  // the stream closed itself
  }
  if (ec == http::error::header_limit) {
    return bad_request(http::status::request_header_fields_too_large,
                       fmt::format("request header over {} bytes\n", kMaxHeaderBytes));
  }
  if (ec == http::error::body_limit) {
    return bad_request(http::status::payload_too_large,
                       fmt::format("request body over {} bytes\n", kMaxBodyBytes));
  }
  if (ec) {
    return bad_request(http::status::bad_request,
                       fmt::format("malformed request: {}\n", ec.message()));
  }
  server_.requests.fetch_add(1);
  if (!rate_.allow()) {
    server_.rate_limited.fetch_add(1);
    server_.bad_requests.fetch_add(1);
    spdlog::warn("http {}: over {} requests/s (http.max_requests_per_s): 429", peer(),
                 server_.config.max_requests_per_s);
    return send_text(http::status::too_many_requests,
                     fmt::format("over {} requests a second (http.max_requests_per_s)\n",
                                 server_.config.max_requests_per_s),
                     parser_->get().version(), parser_->get().keep_alive(), false, true);
  }
  handle(parser_->release());
}

void HttpSession::bad_request(http::status status, const std::string& text) {
  server_.bad_requests.fetch_add(1);
  spdlog::warn("http {}: {} {}", peer(), static_cast<unsigned>(status),
               text.substr(0, text.size() - 1));
  send_text(status, text, 11, false);
}

void HttpSession::handle(http::request<http::string_body> request) {
  const unsigned version = request.version();
  const bool keep_alive = request.keep_alive();
  std::string_view target = view(request.target());
  target = target.substr(0, target.find('?'));
  if (target == "/control") return handle_control(request);
  if (request.method() != http::verb::get) {
    server_.bad_requests.fetch_add(1);
    return send_text(http::status::method_not_allowed,
                     fmt::format("{} is not served: only GET (and POST /control)\n",
                                 view(request.method_string())),
                     version, keep_alive, /*allow_get=*/true);
  }
  if (target == "/ws") return upgrade(std::move(request));
  if (target == "/health") return send_text(http::status::ok, "ok\n", version, keep_alive);
  if (target == "/status") {
    return send(http::status::ok, "application/json", status_json(server_.full_status()), version,
                keep_alive);
  }
  if (target == "/metrics") {
    return send(http::status::ok, "text/plain; version=0.0.4; charset=utf-8",
                metrics_text(server_.full_status()), version, keep_alive);
  }
  if (target == "/frame.jpg" || target == "/frame.png") {
    const bool is_jpeg = target == "/frame.jpg";
    EncodedFrames& encoder = is_jpeg ? server_.jpeg : server_.png;
    encoder.async_latest([self = shared_from_this(), is_jpeg, version,
                          keep_alive](std::shared_ptr<const EncodedFrame> frame) {
      asio::post(self->stream_.get_executor(), [self, frame = std::move(frame), is_jpeg, version,
                                                keep_alive] {
        self->send_frame(frame, is_jpeg ? "image/jpeg" : "image/png", version, keep_alive);
      });
    });
    return;
  }
  if (target == "/stream.mjpg") return start_stream(version);
  if (target.starts_with("/hls/") && !server_.config.hls_directory.empty()) {
    return send_hls_file(target.substr(5), version, keep_alive);
  }
  if (const auto asset = web_asset(target)) {
    return send(http::status::ok, asset->content_type, std::string(asset->body), version,
                keep_alive);
  }
  server_.bad_requests.fetch_add(1);
  send_text(http::status::not_found,
            fmt::format("{} not found (served: {}, /health, /status, /metrics, /frame.jpg, "
                        "/frame.png, /stream.mjpg, /ws, POST /control)\n",
                        target, web_asset_paths()),
            version, keep_alive);
}

// output.hls's playlist and segments, by name only (no folders, nothing but what hlssink2
// writes: live.m3u8 and segmentNNNNN.ts).
void HttpSession::send_hls_file(std::string_view name, unsigned version, bool keep_alive) {
  const bool playlist = name == "live.m3u8";
  const bool segment =
      name.size() > 10 && name.starts_with("segment") && name.ends_with(".ts") &&
      std::all_of(name.begin() + 7, name.end() - 3, [](char c) { return c >= '0' && c <= '9'; });
  std::string body;
  if (playlist || segment) {
    std::ifstream in(server_.config.hls_directory / std::string(name), std::ios::binary);
    if (in.is_open()) {
      body.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
      if (!in.bad()) {
        return send(http::status::ok, playlist ? "application/vnd.apple.mpegurl" : "video/mp2t",
                    std::move(body), version, keep_alive);
      }
    }
  }
  server_.bad_requests.fetch_add(1);
  send_text(http::status::not_found,
            fmt::format("/hls/{} not found (the playlist is /hls/live.m3u8)\n", name), version,
            keep_alive);
}

void HttpSession::handle_control(const http::request<http::string_body>& request) {
  const unsigned version = request.version();
  const bool keep_alive = request.keep_alive();
  if (request.method() != http::verb::post) {
    server_.bad_requests.fetch_add(1);
    auto response = std::make_shared<http::response<http::string_body>>(
        http::status::method_not_allowed, version);
    response->set(http::field::server, kServer);
    response->set(http::field::allow, "POST");
    response->set(http::field::content_type, "text/plain; charset=utf-8");
    response->keep_alive(keep_alive);
    response->body() = "/control takes POST with a JSON command\n";
    response->prepare_payload();
    return write(std::move(response));
  }
  ControlReply reply;
  if (auto refusal = server_.control_refusal(request)) {
    reply = std::move(*refusal);
  } else {
    reply = server_.control(request.body());
  }
  if (reply.http_status >= 400) {
    server_.bad_requests.fetch_add(1);
    spdlog::warn("http {}: control refused ({}): {}", peer(), reply.http_status, reply.body);
  }
  send(static_cast<http::status>(reply.http_status), "application/json", reply.body + "\n", version,
       keep_alive);
}

void HttpSession::upgrade(http::request<http::string_body> request) {
  if (!websocket::is_upgrade(request)) {
    return bad_request(http::status::upgrade_required,
                       "/ws is a WebSocket: send Connection: Upgrade, Upgrade: websocket\n");
  }
  // The socket moves to the WebSocket session, which counts itself as a client; this
  // session ends with this handler.
  streaming_ = false;
  if (counted_) {
    counted_ = false;
    server_.clients.fetch_sub(1);
  }
  std::make_shared<WebSocketSession>(server_, stream_.release_socket(), peer_)
      ->start(std::move(request));
}

void HttpSession::send_frame(const std::shared_ptr<const EncodedFrame>& frame, const char* type,
                             unsigned version, bool keep_alive) {
  if (!frame) {
    return send_text(http::status::service_unavailable,
                     server_.frames.latest() ? "the frame could not be encoded (see the log)\n"
                                             : "no frame rendered yet: try again shortly\n",
                     version, keep_alive);
  }
  auto response = std::make_shared<http::response<http::string_body>>(http::status::ok, version);
  response->set(http::field::server, kServer);
  response->set(http::field::content_type, type);
  response->set(http::field::cache_control, "no-store");
  response->set("X-Frame-Number", std::to_string(frame->number));
  response->set("X-Settings-Version", std::to_string(frame->settings_version));
  response->set("X-Frame-Quality", render::quality_header(frame->quality));
  response->set("X-Scan-Time-Range",
                fmt::format("{:.6f} {:.6f}", frame->oldest_scan_time_s, frame->newest_scan_time_s));
  response->keep_alive(keep_alive);
  response->body() = frame->bytes;
  response->prepare_payload();
  write(std::move(response));
}

void HttpSession::send_text(http::status status, std::string text, unsigned version,
                            bool keep_alive, bool allow_get, bool retry_later) {
  auto response = std::make_shared<http::response<http::string_body>>(status, version);
  response->set(http::field::server, kServer);
  response->set(http::field::content_type, "text/plain; charset=utf-8");
  if (allow_get) response->set(http::field::allow, "GET");
  if (retry_later) response->set(http::field::retry_after, "1");
  response->keep_alive(keep_alive);
  response->body() = std::move(text);
  response->prepare_payload();
  write(std::move(response));
}

void HttpSession::send(http::status status, const char* type, std::string body, unsigned version,
                       bool keep_alive) {
  auto response = std::make_shared<http::response<http::string_body>>(status, version);
  response->set(http::field::server, kServer);
  response->set(http::field::content_type, type);
  response->set(http::field::cache_control, "no-store");
  response->keep_alive(keep_alive);
  response->body() = std::move(body);
  response->prepare_payload();
  write(std::move(response));
}

void HttpSession::write(std::shared_ptr<http::response<http::string_body>> response) {
  const bool keep_alive = response->keep_alive();
  response_ = response;
  stream_.expires_after(kWriteTimeout);
  http::async_write(stream_, *response,
                    [self = shared_from_this(), keep_alive](error_code ec, std::size_t) {
                      self->response_.reset();
                      if (ec) return;  // the client went; the stream is closed
                      if (!keep_alive) return self->close();
                      self->read_request();
                    });
}

void HttpSession::close() {
  error_code ignored;
  stream_.socket().shutdown(tcp::socket::shutdown_send, ignored);
  drain();
}

void HttpSession::drain() {
  stream_.expires_after(kDrainTimeout);
  stream_.async_read_some(asio::buffer(discard_),
                          [self = shared_from_this()](error_code ec, std::size_t) {
                            if (!ec) self->drain();
                          });
}

std::string HttpSession::peer() const {
  return fmt::format("{}:{}", peer_.address().to_string(), peer_.port());
}

}  // namespace echoslice::daemon::http_serving
