#pragma once
// What the HTTP server's sessions share (HttpServer::Impl is this plus the accept loop): the
// configuration, the counters behind /status, the io_context and its acceptor, the shared
// frame encoders, the control handler and its refusals, and the server's limits. Apart so
// that the HTTP, MJPEG and WebSocket sessions, each in its own file, see one definition.

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <thread>
#include <utility>  // boost 1.74 asio needs std::exchange before it
#include <vector>

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <nlohmann/json.hpp>

#include "echoslice/daemon/serve/encoded_frames.hpp"
#include "echoslice/daemon/serve/http_server.hpp"
#include "echoslice/io/net/accept_failures.hpp"

namespace echoslice::daemon::http_serving {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
using asio::ip::tcp;
using boost::system::error_code;

inline constexpr std::uint32_t kMaxHeaderBytes = 8 * 1024;
inline constexpr std::uint32_t kMaxBodyBytes = 16 * 1024;  // a control command; a WebSocket message
inline constexpr std::size_t kMaxQueuedReplies = 64;  // per WebSocket client that does not read
inline constexpr auto kRequestTimeout = std::chrono::seconds(30);  // a request's whole header
inline constexpr auto kWriteTimeout = std::chrono::seconds(30);  // one response, or one MJPEG part
inline constexpr auto kDrainTimeout = std::chrono::seconds(5);   // closing: the client's last bytes
inline constexpr int kThreads = 2;
inline constexpr const char* kServer = "echosliced";

inline std::string_view view(beast::string_view text) { return {text.data(), text.size()}; }

// The value of `name` in the target's query (`/ws?token=abc`), undecoded: tokens are plain.
inline std::optional<std::string_view> query_value(std::string_view target, std::string_view name) {
  const auto question = target.find('?');
  if (question == std::string_view::npos) return std::nullopt;
  std::string_view query = target.substr(question + 1);
  while (!query.empty()) {
    const std::string_view pair = query.substr(0, query.find('&'));
    query.remove_prefix(std::min(query.size(), pair.size() + 1));
    const auto equals = pair.find('=');
    if (pair.substr(0, equals) == name) {
      return equals == std::string_view::npos ? std::string_view() : pair.substr(equals + 1);
    }
  }
  return std::nullopt;
}

// Compares in time independent of where the first difference lies.
inline bool same_token(std::string_view given, std::string_view expected) {
  if (expected.empty()) return false;  // no token configured matches nothing
  unsigned char difference = given.size() == expected.size() ? 0 : 1;
  for (std::size_t i = 0; i < given.size(); ++i) {
    difference |= static_cast<unsigned char>(given[i] ^ expected[i % expected.size()]);
  }
  return difference == 0;
}

// Requests per second, with a burst of one second's worth: a viewer dragging a slider sends
// in bursts, a runaway script is held to the rate.
class RateLimit {
 public:
  explicit RateLimit(std::uint32_t per_s)
      : per_s_(per_s), tokens_(per_s), refilled_(std::chrono::steady_clock::now()) {}
  bool allow() {
    const auto now = std::chrono::steady_clock::now();
    tokens_ = std::min<double>(
        per_s_, tokens_ + per_s_ * std::chrono::duration<double>(now - refilled_).count());
    refilled_ = now;
    if (tokens_ < 1.0) return false;
    tokens_ -= 1.0;
    return true;
  }

 private:
  double per_s_;
  double tokens_;
  std::chrono::steady_clock::time_point refilled_;
};

struct HttpServerState {
  const HttpConfig config;
  LatestFrame& frames;
  const std::function<DaemonStatus()> daemon_status;
  const HttpServer::ControlHandler control;
  const HttpServer::RefusalHandler refuse_control;
  bool loopback = true;  // listening on a loopback address only

  // Declared before the io_context: the sessions it still owns when it is destroyed count
  // themselves out here.
  std::atomic<std::uint32_t> clients{0};
  std::atomic<std::uint32_t> refusing{0};  // 503 answers still being written
  std::atomic<std::uint32_t> stream_clients{0};
  std::atomic<std::uint64_t> requests{0};
  std::atomic<std::uint64_t> refused_clients{0};
  std::atomic<std::uint64_t> bad_requests{0};
  std::atomic<std::uint64_t> stream_parts{0};
  std::atomic<std::uint32_t> websocket_clients{0};
  std::atomic<std::uint64_t> websocket_frames{0};
  std::atomic<std::uint64_t> rate_limited{0};
  std::string address;
  std::uint16_t port = 0;

  asio::io_context context{kThreads};
  tcp::acceptor acceptor{asio::make_strand(context)};  // accepts and the close, in turn
  asio::steady_timer accept_pause{acceptor.get_executor()};
  io::AcceptFailures accept_failures{
      "http", {}, [](const std::string& line) { spdlog::warn("{}", line); }};
  std::vector<std::thread> threads;
  // Declared after the io_context: their waiting handlers own sessions, whose sockets need it.
  EncodedFrames jpeg;
  EncodedFrames png;

  HttpServerState(const HttpConfig& c, LatestFrame& f, std::function<DaemonStatus()> s,
                  HttpServer::ControlHandler ctl, HttpServer::RefusalHandler refuse)
      : config(c),
        frames(f),
        daemon_status(std::move(s)),
        control(std::move(ctl)),
        refuse_control(std::move(refuse)),
        jpeg(f, ImageFormat::Jpeg, static_cast<int>(c.jpeg_quality)),
        png(f, ImageFormat::Png, 0) {}

  HttpStatus status() const {
    HttpStatus s;
    s.url = url();
    s.clients = clients.load();
    s.stream_clients = stream_clients.load();
    s.requests = requests.load();
    s.refused_clients = refused_clients.load();
    s.bad_requests = bad_requests.load();
    s.stream_parts = stream_parts.load();
    s.websocket_clients = websocket_clients.load();
    s.websocket_frames = websocket_frames.load();
    s.rate_limited = rate_limited.load();
    s.jpeg_encoded = jpeg.encoded();
    s.last_jpeg_ms = jpeg.last_encode_ms();
    s.png_encoded = png.encoded();
    s.last_png_ms = png.last_encode_ms();
    return s;
  }

  DaemonStatus full_status() const {
    DaemonStatus s = daemon_status();
    s.http = status();
    return s;
  }

  // Why a control request may not act, or nothing: with http.control_token set it must carry
  // the token (an Authorization: Bearer header, or ?token= where a browser cannot set
  // headers, as on a WebSocket); without one, only while listening on loopback.
  std::optional<ControlReply> control_refusal(
      const http::request<http::string_body>& request) const {
    if (!control)
      return ControlReply{404,
                          R"({"ok": false, "error": "this server takes no control commands"})"};
    if (config.control_token.empty()) {
      if (loopback) return std::nullopt;
      return refused(403, fmt::format("control is off: the server listens beyond loopback ({}) and "
                                      "http.control_token is not set",
                                      config.address));
    }
    std::optional<std::string_view> given;
    const std::string_view authorization = view(request[http::field::authorization]);
    if (authorization.starts_with("Bearer ")) given = authorization.substr(7);
    if (!given) given = query_value(view(request.target()), "token");
    if (!given)
      return refused(401, "control needs the token (Authorization: Bearer TOKEN, or ?token=TOKEN)");
    if (!same_token(*given, config.control_token)) return refused(401, "wrong control token");
    return std::nullopt;
  }

  ControlReply refused(unsigned status, const std::string& why) const {
    if (refuse_control) return refuse_control(status, why);
    return {status, nlohmann::json{{"ok", false}, {"error", why}}.dump(
                        -1, ' ', false, nlohmann::json::error_handler_t::replace)};
  }

  std::string url() const {
    return address.find(':') == std::string::npos ? fmt::format("http://{}:{}/", address, port)
                                                  : fmt::format("http://[{}]:{}/", address, port);
  }
};

}  // namespace echoslice::daemon::http_serving
