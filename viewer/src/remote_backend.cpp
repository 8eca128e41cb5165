// RemoteBackend: a daemon's /ws and /status on a Boost.Asio thread of the backend's own. The
// connection logic is here; the WebSocket's messages are parsed by echoslice::client.

#include "echoslice/viewer/remote_backend.hpp"

#include <deque>
#include <limits>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <thread>
#include <utility>  // boost 1.74 asio needs std::exchange before it
#include <variant>

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>

#include "echoslice/client/websocket_messages.hpp"
#include "echoslice/daemon/serve/frame_encoder.hpp"

namespace echoslice::viewer {

namespace {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using asio::ip::tcp;
using boost::system::error_code;

constexpr auto kRetry = std::chrono::seconds(2);
constexpr auto kStatusEvery = std::chrono::seconds(1);
constexpr auto kStatusTimeout = std::chrono::seconds(5);

}  // namespace

RemoteAddress parse_remote_address(const std::string& text) {
  std::string rest = text;
  for (const char* scheme : {"http://", "ws://"}) {
    if (rest.starts_with(scheme)) rest = rest.substr(std::string(scheme).size());
  }
  if (!rest.empty() && rest.back() == '/') rest.pop_back();
  RemoteAddress address;
  const auto colon = rest.rfind(':');
  address.host = colon == std::string::npos ? rest : rest.substr(0, colon);
  if (colon != std::string::npos) {
    try {
      std::size_t used = 0;
      const int port = std::stoi(rest.substr(colon + 1), &used);
      if (used != rest.size() - colon - 1 || port < 1 || port > 65535)
        throw std::out_of_range("port");
      address.port = static_cast<std::uint16_t>(port);
    } catch (const std::exception&) {
      throw std::invalid_argument(fmt::format(
          "--connect {}: the port must be a number from 1 to 65535 (http://HOST:PORT/)", text));
    }
  }
  if (address.host.empty() || address.host.find('/') != std::string::npos) {
    throw std::invalid_argument(
        fmt::format("--connect {}: expected http://HOST:PORT/, HOST:PORT or HOST", text));
  }
  return address;
}

struct RemoteBackend::Impl {
  const RemoteAddress address;
  const std::string token;
  asio::io_context context;
  asio::steady_timer retry_timer{context};
  asio::steady_timer status_timer{context};
  std::optional<websocket::stream<beast::tcp_stream>> ws;
  beast::flat_buffer in;
  std::optional<client::WebSocketFrameHeader> pending_header;  // its image next
  std::deque<std::string> outgoing;
  bool writing = false;
  bool connected = false;
  std::thread thread;

  // Shared with the window thread.
  mutable std::mutex mutex;
  std::shared_ptr<const daemon::Frame> latest;
  std::vector<std::string> messages;
  std::string status = "{}";
  std::uint64_t accepted = 0;
  std::uint64_t awaiting_replies = 0;

  Impl(RemoteAddress a, std::string t) : address(std::move(a)), token(std::move(t)) {}

  std::string where() const { return fmt::format("{}:{}", address.host, address.port); }

  void say(std::string message) {
    spdlog::warn("remote {}: {}", where(), message);
    std::lock_guard lock(mutex);
    messages.push_back(std::move(message));
  }

  void connect() {
    ws.emplace(asio::make_strand(context));
    auto resolver = std::make_shared<tcp::resolver>(context);
    resolver->async_resolve(address.host, std::to_string(address.port),
                            [this, resolver](error_code ec, tcp::resolver::results_type results) {
                              if (ec) return lost(ec, "cannot resolve");
                              beast::get_lowest_layer(*ws).expires_after(std::chrono::seconds(10));
                              beast::get_lowest_layer(*ws).async_connect(
                                  results, [this](error_code ec2, const tcp::endpoint&) {
                                    if (ec2) return lost(ec2, "cannot connect");
                                    handshake();
                                  });
                            });
  }

  void handshake() {
    beast::get_lowest_layer(*ws).expires_never();
    websocket::stream_base::timeout timeouts{};
    timeouts.handshake_timeout = std::chrono::seconds(10);
    timeouts.idle_timeout = std::chrono::seconds(30);
    timeouts.keep_alive_pings = true;
    ws->set_option(timeouts);
    ws->read_message_max(client::kMaxWebSocketMessageBytes);
    ws->async_handshake(address.host, client::websocket_target(token), [this](error_code ec) {
      if (ec) return lost(ec, "no WebSocket at /ws");
      connected = true;
      spdlog::info("remote {}: connected", where());
      read();
      write_next();
    });
  }

  void read() {
    ws->async_read(in, [this](error_code ec, std::size_t) {
      if (ec) return lost(ec, "connection lost");
      const bool text = ws->got_text();
      std::string data = beast::buffers_to_string(in.data());
      in.consume(in.size());
      if (text) {
        take_text(data);
      } else if (pending_header) {
        take_image(*pending_header, data);
        pending_header.reset();
      }
      read();
    });
  }

  void take_text(const std::string& data) {
    auto message = client::parse_websocket_message(data);
    if (!message) return say(message.error().message);
    if (auto* header = std::get_if<client::WebSocketFrameHeader>(&*message)) {
      pending_header = std::move(*header);
    } else if (const auto* reply = std::get_if<client::WebSocketReply>(&*message)) {
      std::lock_guard lock(mutex);
      if (awaiting_replies > 0) --awaiting_replies;
      if (reply->ok) {
        accepted = std::max(accepted, reply->version);
      } else {
        messages.push_back(reply->error);
      }
    }  // a type this viewer does not know: a later daemon's, ignored
  }

  void take_image(const client::WebSocketFrameHeader& header, const std::string& jpeg) {
    auto image = daemon::decode_jpeg(jpeg);
    if (!image) return say(fmt::format("frame {}: {}", header.number, image.error().message));
    auto frame = std::make_shared<daemon::Frame>();
    frame->number = header.number;
    frame->image = std::move(image.value());
    frame->oldest_scan_time_s = header.oldest_scan_time_s;
    frame->newest_scan_time_s = header.newest_scan_time_s;
    frame->settings_version = header.settings_version;
    frame->rendered_at = std::chrono::steady_clock::now();
    std::lock_guard lock(mutex);
    latest = std::move(frame);
  }

  void write_next() {
    if (writing || !connected || outgoing.empty()) return;
    writing = true;
    ws->text(true);
    ws->async_write(asio::buffer(outgoing.front()), [this](error_code ec, std::size_t) {
      writing = false;
      if (ec) return lost(ec, "cannot send a command");
      outgoing.pop_front();
      write_next();
    });
  }

  // The connection is gone: say so once, and try again shortly. Commands not yet sent wait.
  void lost(error_code ec, const char* what) {
    if (ec == asio::error::operation_aborted && context.stopped()) return;
    const bool was_connected = connected;
    connected = false;
    writing = false;
    pending_header.reset();
    if (was_connected || !retrying) {
      say(fmt::format("{}: {}; trying again every {} s", what, ec.message(), kRetry.count()));
    }
    retrying = true;
    {
      std::lock_guard lock(mutex);
      awaiting_replies = 0;  // what was in flight will not be answered
    }
    retry_timer.expires_after(kRetry);
    retry_timer.async_wait([this](error_code e) {
      if (!e) connect();
    });
  }
  bool retrying = false;

  // GET /status on a connection of its own, once a second. One object holds what the
  // operations use, captured by every handler, so that it lives until the last one ran.
  struct StatusPoll {
    explicit StatusPoll(asio::io_context& context) : resolver(context), stream(context) {}
    tcp::resolver resolver;
    beast::tcp_stream stream;
    http::request<http::empty_body> request{http::verb::get, "/status", 11};
    beast::flat_buffer buffer;
    http::response<http::string_body> response;
  };

  void poll_status() {
    auto poll = std::make_shared<StatusPoll>(context);
    poll->request.set(http::field::host, address.host);
    const auto next = [this] {
      status_timer.expires_after(kStatusEvery);
      status_timer.async_wait([this](error_code e) {
        if (!e) poll_status();
      });
    };
    poll->resolver.async_resolve(
        address.host, std::to_string(address.port),
        [this, poll, next](error_code ec, tcp::resolver::results_type results) {
          if (ec) return next();
          poll->stream.expires_after(kStatusTimeout);
          poll->stream.async_connect(
              results, [this, poll, next](error_code ec2, const tcp::endpoint&) {
                if (ec2) return next();
                http::async_write(
                    poll->stream, poll->request, [this, poll, next](error_code ec3, std::size_t) {
                      if (ec3) return next();
                      http::async_read(poll->stream, poll->buffer, poll->response,
                                       [this, poll, next](error_code ec4, std::size_t) {
                                         if (!ec4 && poll->response.result() == http::status::ok) {
                                           std::lock_guard lock(mutex);
                                           status = poll->response.body();
                                         }
                                         error_code ignored;
                                         poll->stream.socket().shutdown(tcp::socket::shutdown_both,
                                                                        ignored);
                                         next();
                                       });
                    });
              });
        });
  }
};

RemoteBackend::RemoteBackend(RemoteAddress address, std::string token)
    : impl_(std::make_unique<Impl>(std::move(address), std::move(token))) {
  Impl& d = *impl_;
  asio::post(d.context, [&d] {
    d.connect();
    d.poll_status();
  });
  d.thread = std::thread([&d] { d.context.run(); });
}

RemoteBackend::~RemoteBackend() {
  impl_->context.stop();
  if (impl_->thread.joinable()) impl_->thread.join();
}

std::string RemoteBackend::description() const { return "remote: daemon at " + impl_->where(); }

std::shared_ptr<const daemon::Frame> RemoteBackend::newer_frame(std::uint64_t after) {
  std::lock_guard lock(impl_->mutex);
  return impl_->latest && impl_->latest->number > after ? impl_->latest : nullptr;
}

void RemoteBackend::send(const std::string& command) {
  {
    std::lock_guard lock(impl_->mutex);
    ++impl_->awaiting_replies;
  }
  asio::post(impl_->context, [d = impl_.get(), command] {
    d->outgoing.push_back(command);
    d->write_next();
  });
}

std::uint64_t RemoteBackend::accepted_version() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->awaiting_replies > 0 ? std::numeric_limits<std::uint64_t>::max() : impl_->accepted;
}

std::vector<std::string> RemoteBackend::take_messages() {
  std::lock_guard lock(impl_->mutex);
  return std::exchange(impl_->messages, {});
}

std::string RemoteBackend::status_json() {
  std::lock_guard lock(impl_->mutex);
  return impl_->status;
}

}  // namespace echoslice::viewer
