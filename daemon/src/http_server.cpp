#include "echoslice/daemon/http_server.hpp"

#include <array>
#include <atomic>
#include <chrono>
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

#include "echoslice/daemon/encoded_frames.hpp"

namespace echoslice::daemon {

namespace {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
using asio::ip::tcp;
using boost::system::error_code;

constexpr std::uint32_t kMaxHeaderBytes = 8 * 1024;
constexpr auto kRequestTimeout = std::chrono::seconds(30);  // a request's whole header
constexpr auto kWriteTimeout = std::chrono::seconds(30);    // one response, or one MJPEG part
constexpr auto kDrainTimeout = std::chrono::seconds(5);    // closing: the client's last bytes
constexpr int kThreads = 2;
constexpr std::string_view kBoundary = "echosliceframe";
constexpr const char* kServer = "echosliced";

std::string_view view(beast::string_view text) { return {text.data(), text.size()}; }

}  // namespace

struct HttpServer::Impl {
  const HttpConfig config;
  LatestFrame& frames;
  const std::function<DaemonStatus()> daemon_status;

  // Declared before the io_context: the sessions it still owns when it is destroyed count
  // themselves out here.
  std::atomic<std::uint32_t> clients{0};
  std::atomic<std::uint32_t> stream_clients{0};
  std::atomic<std::uint64_t> requests{0};
  std::atomic<std::uint64_t> refused_clients{0};
  std::atomic<std::uint64_t> bad_requests{0};
  std::atomic<std::uint64_t> stream_parts{0};
  std::string address;
  std::uint16_t port = 0;

  asio::io_context context{kThreads};
  tcp::acceptor acceptor{asio::make_strand(context)};  // accepts and the close, in turn
  std::vector<std::thread> threads;
  // Declared after the io_context: their waiting handlers own sessions, whose sockets need it.
  EncodedFrames jpeg;
  EncodedFrames png;

  Impl(const HttpConfig& c, LatestFrame& f, std::function<DaemonStatus()> s)
      : config(c),
        frames(f),
        daemon_status(std::move(s)),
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

  std::string url() const {
    return address.find(':') == std::string::npos ? fmt::format("http://{}:{}/", address, port)
                                                  : fmt::format("http://[{}]:{}/", address, port);
  }

  // One connection, on its own strand: requests one after the other (keep-alive), or, after
  // GET /stream.mjpg, MJPEG parts until the client goes.
  class Session : public std::enable_shared_from_this<Session> {
   public:
    Session(Impl& server, tcp::socket socket, bool counted)
        : server_(server), stream_(std::move(socket)), counted_(counted) {
      if (counted_) server_.clients.fetch_add(1);
      error_code ec;
      peer_ = stream_.socket().remote_endpoint(ec);
    }
    ~Session() { end_stream(); }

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
      parser_->body_limit(0);  // a GET has none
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
      if (ec) {
        return bad_request(http::status::bad_request,
                           fmt::format("malformed request: {}\n", ec.message()));
      }
      server_.requests.fetch_add(1);
      handle(parser_->get());
    }

    void bad_request(http::status status, const std::string& text) {
      server_.bad_requests.fetch_add(1);
      spdlog::warn("http {}: {} {}", peer(), static_cast<unsigned>(status), text.substr(0, text.size() - 1));
      send_text(status, text, 11, false);
    }

    void handle(const http::request<http::empty_body>& request) {
      const unsigned version = request.version();
      const bool keep_alive = request.keep_alive();
      if (request.method() != http::verb::get) {
        server_.bad_requests.fetch_add(1);
        return send_text(http::status::method_not_allowed,
                         fmt::format("{} is not served: only GET\n", view(request.method_string())),
                         version, keep_alive, /*allow_get=*/true);
      }
      std::string_view target = view(request.target());
      target = target.substr(0, target.find('?'));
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
      server_.bad_requests.fetch_add(1);
      send_text(http::status::not_found,
                fmt::format("{} not found (served: /health, /status, /metrics, /frame.jpg, "
                            "/frame.png, /stream.mjpg)\n",
                            target),
                version, keep_alive);
    }

    void send_frame(const std::shared_ptr<const EncodedFrame>& frame, const char* type,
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
      response->set("X-Scan-Time-Range",
                    fmt::format("{:.6f} {:.6f}", frame->oldest_scan_time_s, frame->newest_scan_time_s));
      response->keep_alive(keep_alive);
      response->body() = frame->bytes;
      response->prepare_payload();
      write(std::move(response));
    }

    void send_text(http::status status, std::string text, unsigned version, bool keep_alive,
                   bool allow_get = false) {
      auto response = std::make_shared<http::response<http::string_body>>(status, version);
      response->set(http::field::server, kServer);
      response->set(http::field::content_type, "text/plain; charset=utf-8");
      if (allow_get) response->set(http::field::allow, "GET");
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
      stream_.socket().async_read_some(asio::buffer(discard_),
                                        [self = shared_from_this()](error_code ec, std::size_t) {
                                          if (!ec) return self->watch_for_close();
                                          if (self->streaming_) {
                                            spdlog::info("http {}: stream client went after {} frames",
                                                         self->peer(), self->parts_);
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
      server_.jpeg.async_newer(sent_, [self = shared_from_this()](
                                          std::shared_ptr<const EncodedFrame> frame) {
        asio::post(self->stream_.get_executor(),
                   [self, frame = std::move(frame)] { self->write_part(frame); });
      });
    }

    void write_part(std::shared_ptr<const EncodedFrame> frame) {
      if (!streaming_) return;  // the client went while the frame was encoded
      if (!frame) {  // this frame failed to encode (logged): wait for the next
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

    std::string peer() const { return fmt::format("{}:{}", peer_.address().to_string(), peer_.port()); }

    static constexpr std::string_view kCrLf = "\r\n";
    Impl& server_;
    beast::tcp_stream stream_;
    tcp::endpoint peer_;
    bool counted_;
    beast::flat_buffer buffer_;
    std::optional<http::request_parser<http::empty_body>> parser_;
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

  void accept() {
    acceptor.async_accept(asio::make_strand(context), [this](error_code ec, tcp::socket socket) {
      if (ec == asio::error::operation_aborted || !acceptor.is_open()) return;  // stopping
      if (ec) {
        spdlog::warn("http: accept failed: {}", ec.message());
      } else if (clients.load() >= config.max_clients) {
        refused_clients.fetch_add(1);
        std::make_shared<Session>(*this, std::move(socket), false)->refuse();
      } else {
        std::make_shared<Session>(*this, std::move(socket), true)->start();
      }
      accept();
    });
  }
};

HttpServer::HttpServer(const HttpConfig& config, LatestFrame& frames,
                       std::function<DaemonStatus()> status)
    : impl_(std::make_unique<Impl>(config, frames, std::move(status))) {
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
