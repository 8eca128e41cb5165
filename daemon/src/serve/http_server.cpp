#include "echoslice/daemon/serve/http_server.hpp"

#include <array>
#include <atomic>
#include <chrono>
#include <deque>
#include <optional>
#include <stdexcept>
#include <string_view>
#include <thread>
#include <utility>  // boost 1.74 asio needs std::exchange before it
#include <vector>

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <nlohmann/json.hpp>

#include "echoslice/daemon/serve/encoded_frames.hpp"
#include "echoslice/io/net/accept_retry.hpp"
#include "web_assets.hpp"

namespace echoslice::daemon {

namespace {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using asio::ip::tcp;
using boost::system::error_code;

constexpr std::uint32_t kMaxHeaderBytes = 8 * 1024;
constexpr std::uint32_t kMaxBodyBytes = 16 * 1024;  // a control command; a WebSocket message
constexpr std::size_t kMaxQueuedReplies = 64;       // per WebSocket client that does not read
constexpr auto kRequestTimeout = std::chrono::seconds(30);  // a request's whole header
constexpr auto kWriteTimeout = std::chrono::seconds(30);    // one response, or one MJPEG part
constexpr auto kDrainTimeout = std::chrono::seconds(5);     // closing: the client's last bytes
constexpr int kThreads = 2;
constexpr std::string_view kBoundary = "echosliceframe";
constexpr const char* kServer = "echosliced";

std::string_view view(beast::string_view text) { return {text.data(), text.size()}; }

// The value of `name` in the target's query (`/ws?token=abc`), undecoded: tokens are plain.
std::optional<std::string_view> query_value(std::string_view target, std::string_view name) {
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
bool same_token(std::string_view given, std::string_view expected) {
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

}  // namespace

struct HttpServer::Impl {
  const HttpConfig config;
  LatestFrame& frames;
  const std::function<DaemonStatus()> daemon_status;
  const ControlHandler control;
  const RefusalHandler refuse_control;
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

  Impl(const HttpConfig& c, LatestFrame& f, std::function<DaemonStatus()> s, ControlHandler ctl,
       RefusalHandler refuse)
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

  // One connection, on its own strand: requests one after the other (keep-alive), or, after
  // GET /stream.mjpg, MJPEG parts until the client goes.
  class Session : public std::enable_shared_from_this<Session> {
   public:
    Session(Impl& server, tcp::socket socket, bool counted)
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
    ~Session() {
      end_stream();
      if (refusing_) server_.refusing.fetch_sub(1);
    }

    void start() {
      asio::dispatch(stream_.get_executor(),
                     beast::bind_front_handler(&Session::read_request, shared_from_this()));
    }

    // Over http.max_clients: one answer, then the connection closes.
    void refuse() {
      asio::dispatch(stream_.get_executor(), [self = shared_from_this()] {
        self->send_text(http::status::service_unavailable,
                        fmt::format("too many clients (http.max_clients = {})\n",
                                    self->server_.config.max_clients),
                        11, false);
      });
    }

   private:
    void read_request() {
      parser_.emplace();
      parser_->header_limit(kMaxHeaderBytes);
      parser_->body_limit(kMaxBodyBytes);
      stream_.expires_after(kRequestTimeout);
      http::async_read(stream_, buffer_, *parser_,
                       beast::bind_front_handler(&Session::on_read, shared_from_this()));
    }

    void on_read(error_code ec, std::size_t) {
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

    void bad_request(http::status status, const std::string& text) {
      server_.bad_requests.fetch_add(1);
      spdlog::warn("http {}: {} {}", peer(), static_cast<unsigned>(status),
                   text.substr(0, text.size() - 1));
      send_text(status, text, 11, false);
    }

    void handle(http::request<http::string_body> request) {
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
        return send(http::status::ok, "application/json", status_json(server_.full_status()),
                    version, keep_alive);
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
          asio::post(self->stream_.get_executor(), [self, frame = std::move(frame), is_jpeg,
                                                    version, keep_alive] {
            self->send_frame(frame, is_jpeg ? "image/jpeg" : "image/png", version, keep_alive);
          });
        });
        return;
      }
      if (target == "/stream.mjpg") return start_stream(version);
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

    // POST /control: one command (docs/protocol.md, "Control"), answered with its reply.
    void handle_control(const http::request<http::string_body>& request) {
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
      send(static_cast<http::status>(reply.http_status), "application/json", reply.body + "\n",
           version, keep_alive);
    }

    // GET /ws: the connection becomes a WebSocket session (frames out, commands in).
    void upgrade(http::request<http::string_body> request);

    void send_frame(const std::shared_ptr<const EncodedFrame>& frame, const char* type,
                    unsigned version, bool keep_alive) {
      if (!frame) {
        return send_text(http::status::service_unavailable,
                         server_.frames.latest() ? "the frame could not be encoded (see the log)\n"
                                                 : "no frame rendered yet: try again shortly\n",
                         version, keep_alive);
      }
      auto response =
          std::make_shared<http::response<http::string_body>>(http::status::ok, version);
      response->set(http::field::server, kServer);
      response->set(http::field::content_type, type);
      response->set(http::field::cache_control, "no-store");
      response->set("X-Frame-Number", std::to_string(frame->number));
      response->set("X-Settings-Version", std::to_string(frame->settings_version));
      response->set("X-Scan-Time-Range", fmt::format("{:.6f} {:.6f}", frame->oldest_scan_time_s,
                                                     frame->newest_scan_time_s));
      response->keep_alive(keep_alive);
      response->body() = frame->bytes;
      response->prepare_payload();
      write(std::move(response));
    }

    void send_text(http::status status, std::string text, unsigned version, bool keep_alive,
                   bool allow_get = false, bool retry_later = false) {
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

    void send(http::status status, const char* type, std::string body, unsigned version,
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

    void write(std::shared_ptr<http::response<http::string_body>> response) {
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

    // multipart/x-mixed-replace: a part per frame, each the newest when the client has taken
    // the previous one; without Content-Length, the response ends when the connection does.
    void start_stream(unsigned version) {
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

    // A client that goes while the stream waits for a frame is seen now, not at the next
    // frame (which may be long in coming: a finished replay). What it sends is ignored. The
    // bare socket: the stream's write timeouts are not this read's.
    void watch_for_close() {
      stream_.socket().async_read_some(asio::buffer(discard_), [self = shared_from_this()](
                                                                   error_code ec, std::size_t) {
        if (!ec) return self->watch_for_close();
        if (self->streaming_) {
          spdlog::info("http {}: stream client went after {} frames", self->peer(), self->parts_);
        }
        self->end_stream();
      });
    }

    // The connection is done: it no longer counts, and the socket closes (a write in flight
    // ends with operation_aborted). The session itself ends with the last handler holding it.
    void end_stream() {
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

    void next_part() {
      stream_.expires_never();  // waiting for a frame is not the client's delay
      server_.jpeg.async_newer(
          sent_, [self = shared_from_this()](std::shared_ptr<const EncodedFrame> frame) {
            asio::post(self->stream_.get_executor(),
                       [self, frame = std::move(frame)] { self->write_part(frame); });
          });
    }

    void write_part(std::shared_ptr<const EncodedFrame> frame) {
      if (!streaming_) return;  // the client went while the frame was encoded
      if (!frame) {             // this frame failed to encode (logged): wait for the next
        sent_ = server_.frames.latest() ? server_.frames.latest()->number : sent_;
        return next_part();
      }
      part_ = std::move(frame);
      part_head_ = fmt::format(
          "--{}\r\nContent-Type: image/jpeg\r\nContent-Length: {}\r\nX-Frame-Number: {}\r\n"
          "X-Scan-Time-Range: {:.6f} {:.6f}\r\n\r\n",
          kBoundary, part_->bytes.size(), part_->number, part_->oldest_scan_time_s,
          part_->newest_scan_time_s);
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

    // Ends the connection after the last response: no more sending, then what the client
    // still sends (the rest of an oversized header) is read and dropped until it closes, so
    // that unread bytes do not make the kernel reset the connection before the client has
    // read the answer.
    void close() {
      error_code ignored;
      stream_.socket().shutdown(tcp::socket::shutdown_send, ignored);
      drain();
    }

    void drain() {
      stream_.expires_after(kDrainTimeout);
      stream_.async_read_some(asio::buffer(discard_),
                              [self = shared_from_this()](error_code ec, std::size_t) {
                                if (!ec) self->drain();
                              });
    }

    std::string peer() const {
      return fmt::format("{}:{}", peer_.address().to_string(), peer_.port());
    }

    static constexpr std::string_view kCrLf = "\r\n";
    Impl& server_;
    beast::tcp_stream stream_;
    tcp::endpoint peer_;
    bool counted_;
    const bool refusing_;  // over the limit: a 503, then the close
    beast::flat_buffer buffer_;
    std::optional<http::request_parser<http::string_body>> parser_;
    RateLimit rate_;
    std::shared_ptr<http::response<http::string_body>> response_;  // alive while written
    bool streaming_ = false;
    std::optional<http::response<http::empty_body>> stream_head_;
    std::optional<http::response_serializer<http::empty_body>> head_writer_;
    std::uint64_t sent_ = 0;  // the newest frame number sent on the stream
    std::uint64_t parts_ = 0;
    std::shared_ptr<const EncodedFrame> part_;  // alive while written
    std::string part_head_;
    std::array<char, 512> discard_{};
  };

  // A WebSocket client (GET /ws): the newest frame as a text header then a binary JPEG
  // message, whenever the client has taken the previous one; commands in as text messages,
  // each answered with a reply message. One strand; one write at a time, replies first, so
  // a client that does not read holds only itself (its replies are bounded).
  class WebSocketSession : public std::enable_shared_from_this<WebSocketSession> {
   public:
    WebSocketSession(Impl& server, tcp::socket socket, tcp::endpoint peer)
        : server_(server),
          ws_(std::move(socket)),
          peer_(peer),
          rate_(server.config.max_requests_per_s) {
      server_.clients.fetch_add(1);
    }
    ~WebSocketSession() {
      if (open_) server_.websocket_clients.fetch_sub(1);
      server_.clients.fetch_sub(1);
    }

    void start(http::request<http::string_body> request) {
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

   private:
    void read() {
      ws_.async_read(in_, [self = shared_from_this()](error_code ec, std::size_t) {
        if (ec) return self->end(ec);
        std::string command = beast::buffers_to_string(self->in_.data());
        self->in_.consume(self->in_.size());
        self->answer(self->ws_.got_text(), command);
        self->read();
      });
    }

    void answer(bool text, const std::string& command) {
      ControlReply reply;
      if (!text) {
        reply = server_.refused(400, "commands are text messages of JSON");
      } else if (!rate_.allow()) {
        server_.rate_limited.fetch_add(1);
        reply =
            server_.refused(429, fmt::format("over {} commands a second (http.max_requests_per_s)",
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

    void want_frame() {
      if (waiting_for_frame_ || !open_) return;
      waiting_for_frame_ = true;
      server_.jpeg.async_newer(
          sent_, [self = shared_from_this()](std::shared_ptr<const EncodedFrame> frame) {
            asio::post(self->ws_.get_executor(), [self, frame = std::move(frame)] {
              self->waiting_for_frame_ = false;
              if (!frame) {  // failed to encode (logged): the next one
                if (const auto latest = self->server_.frames.latest()) self->sent_ = latest->number;
                return self->want_frame();
              }
              self->next_frame_ = frame;
              self->pump();
            });
          });
    }

    // The next write, if none is in flight: a reply, else the newest frame's header, then its
    // image right after (nothing may come between the two).
    void pump() {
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
      frame_header_ = nlohmann::json{{"type", "frame"},
                                     {"number", frame_->number},
                                     {"width", frame_->width},
                                     {"height", frame_->height},
                                     {"format", "jpeg"},
                                     {"bytes", frame_->bytes.size()},
                                     {"scan_time_range",
                                      {frame_->oldest_scan_time_s, frame_->newest_scan_time_s}},
                                     {"settings_version", frame_->settings_version}}
                          .dump();
      writing_ = true;
      ws_.text(true);
      ws_.async_write(asio::buffer(frame_header_),
                      [self = shared_from_this()](error_code ec, std::size_t) {
                        if (ec) {
                          self->writing_ = false;
                          return self->end(ec);
                        }
                        self->ws_.binary(true);
                        self->ws_.async_write(asio::buffer(self->frame_->bytes),
                                              [self](error_code ec2, std::size_t) {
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

    // A client too far behind: the socket closes (a write in flight ends with an error; no
    // close frame, which would be a second write).
    void drop() {
      if (!open_) return;
      error_code ignored;
      beast::get_lowest_layer(ws_).socket().close(ignored);
      end({});
    }

    void end(error_code ec) {
      if (!open_) return;
      open_ = false;
      server_.websocket_clients.fetch_sub(1);
      if (ec && ec != websocket::error::closed && ec != asio::error::operation_aborted) {
        spdlog::info("ws {}: ended after {} frames ({})", peer(), frames_sent_, ec.message());
      } else {
        spdlog::info("ws {}: closed after {} frames", peer(), frames_sent_);
      }
    }

    std::string peer() const {
      return fmt::format("{}:{}", peer_.address().to_string(), peer_.port());
    }

    Impl& server_;
    websocket::stream<beast::tcp_stream> ws_;
    tcp::endpoint peer_;
    RateLimit rate_;
    std::optional<ControlReply> authorisation_;  // why commands are refused, or none
    bool open_ = false;
    beast::flat_buffer in_;
    std::deque<std::string> replies_;
    bool writing_ = false;
    bool waiting_for_frame_ = false;
    std::shared_ptr<const EncodedFrame> next_frame_;  // the newest not yet sent
    std::shared_ptr<const EncodedFrame> frame_;       // alive while written
    std::string frame_header_;
    std::uint64_t sent_ = 0;
    std::uint64_t frames_sent_ = 0;
  };

  void accept() {
    acceptor.async_accept(asio::make_strand(context), [this](error_code ec, tcp::socket socket) {
      if (ec == asio::error::operation_aborted || !acceptor.is_open()) return;  // stopping
      if (ec) {
        // Out of descriptors the connection stays in the backlog: pause, do not spin.
        return io::accept_again_after(accept_failures, accept_pause, ec, [this] { accept(); });
      }
      accept_failures.accepted();
      if (clients.load() >= config.max_clients) {
        refused_clients.fetch_add(1);
        // A flood of refusals beyond max_clients of them is closed at once, holding no
        // descriptor.
        if (refusing.load() >= config.max_clients) {
          error_code ignored;
          socket.close(ignored);
        } else {
          std::make_shared<Session>(*this, std::move(socket), false)->refuse();
        }
      } else {
        std::make_shared<Session>(*this, std::move(socket), true)->start();
      }
      accept();
    });
  }
};

void HttpServer::Impl::Session::upgrade(http::request<http::string_body> request) {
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

HttpServer::HttpServer(const HttpConfig& config, LatestFrame& frames,
                       std::function<DaemonStatus()> status, ControlHandler control,
                       RefusalHandler refuse)
    : impl_(std::make_unique<Impl>(config, frames, std::move(status), std::move(control),
                                   std::move(refuse))) {
  Impl& d = *impl_;
  error_code ec;
  const auto ip = asio::ip::make_address(config.address, ec);
  if (ec) {
    throw std::runtime_error(
        fmt::format("http.listen: \"{}\" is not an IP address ({})", config.address, ec.message()));
  }
  const tcp::endpoint endpoint(ip, config.port);
  d.acceptor.open(endpoint.protocol(), ec);
  if (!ec) d.acceptor.set_option(tcp::acceptor::reuse_address(true), ec);
  if (!ec) d.acceptor.bind(endpoint, ec);
  if (!ec) d.acceptor.listen(asio::socket_base::max_listen_connections, ec);
  if (ec) {
    throw std::runtime_error(fmt::format("http.listen: cannot listen on {}:{}: {}", config.address,
                                         config.port, ec.message()));
  }
  d.address = config.address;
  d.loopback = ip.is_loopback();
  if (!d.loopback && config.control_token.empty()) {
    spdlog::warn(
        "http: listening beyond loopback ({}) without http.control_token: control "
        "commands are refused; frames and status are served to anyone who can reach it",
        config.address);
  }
  d.port = d.acceptor.local_endpoint().port();
  d.accept();
  for (int i = 0; i < kThreads; ++i) d.threads.emplace_back([&d] { d.context.run(); });
}

HttpServer::~HttpServer() { stop(); }

void HttpServer::stop() {
  Impl& d = *impl_;
  if (d.threads.empty()) return;
  asio::post(d.acceptor.get_executor(), [&d] {
    error_code ignored;
    d.acceptor.close(ignored);
    d.accept_pause.cancel();
  });
  d.context.stop();
  for (std::thread& thread : d.threads) thread.join();
  d.threads.clear();
  d.jpeg.stop();
  d.png.stop();
}

std::uint16_t HttpServer::port() const { return impl_->port; }
std::string HttpServer::url() const { return impl_->url(); }
HttpStatus HttpServer::status() const { return impl_->status(); }

}  // namespace echoslice::daemon
