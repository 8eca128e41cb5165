#include "echoslice/io/sources/tcp_scan_server.hpp"

#include <chrono>
#include <cmath>
#include <stdexcept>
#include <utility>  // boost 1.74 asio needs std::exchange before it

#include <fmt/format.h>
#include <boost/asio.hpp>

#include "echoslice/io/net/accept_loop.hpp"
#include "echoslice/io/sources/source_thread.hpp"
#include "stream_ingest.hpp"

namespace echoslice::io {

namespace asio = boost::asio;
using asio::ip::tcp;
using Clock = std::chrono::steady_clock;

struct TcpScanServer::Impl {
  // Before the io_context: the sessions it still owns when destroyed count themselves out here.
  SourceCounters counters;
  asio::io_context context;
  tcp::acceptor acceptor{context};
  asio::steady_timer accept_pause{context};
  ScanQueue& queue;
  DecoderLimits limits;
  std::function<void(const Rejected&)> on_rejected;
  TcpServerOptions options;
  Clock::duration idle_timeout{};
  SourceThread thread;  // runs the context; its token ends a push blocked on a full queue
  std::string address;
  std::uint16_t port = 0;
  std::string name;  // "tcp listen 127.0.0.1:5600"
  AcceptFailures accept_failures;
  ThrottledCount refusals;
  ThrottledCount idle_closures;

  Impl(ScanQueue& q, DecoderLimits l, std::function<void(const Rejected&)> report,
       TcpServerOptions o)
      : queue(q),
        limits(l),
        on_rejected(std::move(report)),
        options(std::move(o)),
        accept_failures("", options.accept, options.log),
        refusals(options.accept.log_interval),
        idle_closures(options.accept.log_interval) {
    counters.listens = true;
  }

  void log(const std::string& line) const {
    if (options.log) options.log(line);
  }

  // One connection: read, decode, hand over. Pushing may block while the queue is full,
  // which holds this IO thread and so slows every sender rather than dropping scans.
  struct Session : std::enable_shared_from_this<Session> {
    Session(Impl& server, tcp::socket s)
        : impl(server), socket(std::move(s)), idle(server.context), decoder(server.limits) {
      impl.counters.connections_open.fetch_add(1);
    }
    ~Session() { impl.counters.connections_open.fetch_sub(1); }
    Impl& impl;
    tcp::socket socket;
    asio::steady_timer idle;
    Clock::time_point last_heard = Clock::now();
    FrameDecoder decoder;
    std::array<std::uint8_t, 64 * 1024> buffer{};

    void start() {
      read();
      if (impl.idle_timeout != Clock::duration::zero()) watch_idle(impl.idle_timeout);
    }

    // One timer a connection, not re-armed per read: when it fires, a sender heard within the
    // timeout is given the rest of it; one silent for all of it is closed.
    void watch_idle(Clock::duration wait) {
      idle.expires_after(wait);
      idle.async_wait([self = shared_from_this()](boost::system::error_code ec) {
        if (ec || !self->socket.is_open()) return;  // the connection ended
        const Clock::duration silent = Clock::now() - self->last_heard;
        if (silent < self->impl.idle_timeout) {
          return self->watch_idle(self->impl.idle_timeout - silent);
        }
        // Bytes waiting: the sender was not silent, this thread was held (a full queue).
        boost::system::error_code available_ec;
        if (self->socket.available(available_ec) > 0 && !available_ec) {
          return self->watch_idle(self->impl.idle_timeout);
        }
        self->impl.counters.connections_idle_closed.fetch_add(1);
        if (const auto count = self->impl.idle_closures.add(Clock::now())) {
          self->impl.log(fmt::format(
              "{}: closed {} connection{} silent for {} s (source.idle_timeout_s)", self->impl.name,
              *count, *count == 1 ? "" : "s", self->impl.options.idle_timeout_s));
        }
        boost::system::error_code ignored;
        self->socket.close(ignored);  // the read ends with operation_aborted
      });
    }

    void read() {
      auto self = shared_from_this();
      socket.async_read_some(
          asio::buffer(buffer), [self](boost::system::error_code ec, std::size_t n) {
            if (n > 0) self->last_heard = Clock::now();
            if (n > 0 && !detail::ingest_bytes(self->decoder, std::span(self->buffer.data(), n),
                                               self->impl.queue, self->impl.counters,
                                               self->impl.on_rejected, self->impl.thread.token())) {
              return;  // shutting down
            }
            if (ec) {  // the peer closed, the connection broke or was closed idle: what was cut
                       // short is counted
              self->idle.cancel();
              detail::end_stream(self->decoder, self->impl.counters, self->impl.on_rejected);
              return;
            }
            self->read();
          });
    }
  };

  void accept() {
    accept_connections(
        {acceptor, accept_failures, accept_pause}, [this] { return context.get_executor(); },
        [this](tcp::socket socket) { admit(std::move(socket)); },
        [this](const boost::system::error_code&) { counters.accept_failures.fetch_add(1); });
  }

  // A connection accepted: a session, or refused over source.max_connections.
  void admit(tcp::socket socket) {
    counters.connections.fetch_add(1);
    if (counters.connections_open.load() >= options.max_connections) {
      counters.connections_refused.fetch_add(1);
      if (const auto count = refusals.add(Clock::now())) {
        boost::system::error_code peer_ec;
        const auto peer = socket.remote_endpoint(peer_ec);
        log(
            fmt::format("{}: refused {} connection{} over source.max_connections = {} (the "
                        "last from {})",
                        name, *count, *count == 1 ? "" : "s", options.max_connections,
                        peer_ec ? std::string("an unknown peer")
                                : fmt::format("{}:{}", peer.address().to_string(), peer.port())));
      }
      boost::system::error_code ignored;
      socket.close(ignored);  // at once: a refused sender holds no descriptor
    } else {
      std::make_shared<Session>(*this, std::move(socket))->start();
    }
  }
};

TcpScanServer::TcpScanServer(const std::string& address, std::uint16_t port, ScanQueue& queue,
                             DecoderLimits limits, std::function<void(const Rejected&)> on_rejected,
                             TcpServerOptions options) {
  if (options.max_connections == 0) {
    throw std::invalid_argument("source.max_connections = 0: must be at least 1");
  }
  if (!std::isfinite(options.idle_timeout_s) || options.idle_timeout_s < 0.0) {
    throw std::invalid_argument(
        fmt::format("source.idle_timeout_s = {}: must be a number of seconds, 0 for none",
                    options.idle_timeout_s));
  }
  impl_ = std::make_unique<Impl>(queue, limits, std::move(on_rejected), std::move(options));
  impl_->idle_timeout = std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(impl_->options.idle_timeout_s));
  boost::system::error_code ec;
  const auto ip = asio::ip::make_address(address, ec);
  if (ec) throw std::runtime_error(fmt::format("tcp listen {}: {}", address, ec.message()));
  const tcp::endpoint endpoint(ip, port);
  if (ec = listen_on(impl_->acceptor, endpoint); ec) {
    throw std::runtime_error(
        fmt::format("cannot listen for scans on {}:{}: {}", address, port, ec.message()));
  }
  impl_->address = address;
  impl_->port = impl_->acceptor.local_endpoint().port();
  impl_->name = description();
  impl_->accept_failures = AcceptFailures(impl_->name, impl_->options.accept, impl_->options.log);
  impl_->accept();
  impl_->thread.start([this](std::stop_token) { impl_->context.run(); },
                      [this] {
                        asio::post(impl_->context, [this] {
                          boost::system::error_code ignored;
                          impl_->acceptor.close(ignored);
                          impl_->accept_pause.cancel();
                        });
                        impl_->context.stop();
                      });
}

TcpScanServer::~TcpScanServer() { stop(); }

void TcpScanServer::stop() {
  impl_->thread.stop();  // a session blocked in push() returns on the thread's token
}

std::uint16_t TcpScanServer::port() const { return impl_->port; }
std::string TcpScanServer::description() const {
  return fmt::format("tcp listen {}:{}", impl_->address, impl_->port);
}
const SourceCounters& TcpScanServer::counters() const { return impl_->counters; }

}  // namespace echoslice::io
