// The public HttpServer: it binds the listener, accepts connections (within
// http.max_clients, or one refusal each), runs the IO threads and stops them. What a
// connection does is the sessions' (serve/http/): kept apart so that this file reads as the
// server's lifetime alone.

#include "echoslice/daemon/serve/http_server.hpp"

#include <memory>
#include <stdexcept>
#include <thread>
#include <utility>  // boost 1.74 asio needs std::exchange before it

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <boost/asio.hpp>

#include "echoslice/io/net/accept_loop.hpp"
#include "serve/http/http_server_state.hpp"
#include "serve/http/http_session.hpp"

namespace echoslice::daemon {

namespace {

namespace asio = boost::asio;
using asio::ip::tcp;
using boost::system::error_code;
using http_serving::HttpSession;
using http_serving::kThreads;

}  // namespace

// The shared state and the loop that accepts into it.
struct HttpServer::Impl : http_serving::HttpServerState {
  using HttpServerState::HttpServerState;
  void accept();
  void admit(tcp::socket socket);
};

void HttpServer::Impl::accept() {
  io::accept_connections(
      {acceptor, accept_failures, accept_pause}, [this] { return asio::make_strand(context); },
      [this](tcp::socket socket) { admit(std::move(socket)); }, [](const error_code&) {});
}

// A connection accepted: a session, or refused over max_clients.
void HttpServer::Impl::admit(tcp::socket socket) {
  if (clients.load() >= config.max_clients) {
    refused_clients.fetch_add(1);
    // A flood of refusals beyond max_clients of them is closed at once, holding no
    // descriptor.
    if (refusing.load() >= config.max_clients) {
      error_code ignored;
      socket.close(ignored);
    } else {
      std::make_shared<HttpSession>(*this, std::move(socket), false)->refuse();
    }
  } else {
    std::make_shared<HttpSession>(*this, std::move(socket), true)->start();
  }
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
  if (ec = io::listen_on(d.acceptor, endpoint); ec) {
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
