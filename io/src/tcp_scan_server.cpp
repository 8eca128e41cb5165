#include "echoslice/io/tcp_scan_server.hpp"

#include <stdexcept>
#include <thread>
#include <utility>  // boost 1.74 asio needs std::exchange before it

#include <fmt/format.h>
#include <boost/asio.hpp>

#include "stream_ingest.hpp"

namespace echoslice::io {

namespace asio = boost::asio;
using asio::ip::tcp;

struct TcpScanServer::Impl {
  asio::io_context context;
  tcp::acceptor acceptor{context};
  ScanQueue& queue;
  DecoderLimits limits;
  std::function<void(const Rejected&)> on_rejected;
  SourceCounters counters;
  // Ends a push blocked on a full queue: the queue may be shared by other sources.
  std::stop_source stopping;
  std::thread thread;
  std::string address;
  std::uint16_t port = 0;

  Impl(ScanQueue& q, DecoderLimits l, std::function<void(const Rejected&)> report)
      : queue(q), limits(l), on_rejected(std::move(report)) {}

  // One connection: read, decode, hand over. Pushing may block while the queue is full,
  // which holds this IO thread and so slows every sender rather than dropping scans.
  struct Session : std::enable_shared_from_this<Session> {
    Session(Impl& server, tcp::socket s)
        : impl(server), socket(std::move(s)), decoder(server.limits) {}
    Impl& impl;
    tcp::socket socket;
    FrameDecoder decoder;
    std::array<std::uint8_t, 64 * 1024> buffer{};

    void read() {
      auto self = shared_from_this();
      socket.async_read_some(
          asio::buffer(buffer), [self](boost::system::error_code ec, std::size_t n) {
            if (n > 0 &&
                !detail::ingest_bytes(self->decoder, std::span(self->buffer.data(), n),
                                      self->impl.queue, self->impl.counters, self->impl.on_rejected,
                                      self->impl.stopping.get_token())) {
              return;  // shutting down
            }
            if (ec) {  // the peer closed, or the connection broke: what was cut short is counted
              detail::end_stream(self->decoder, self->impl.counters, self->impl.on_rejected);
              return;
            }
            self->read();
          });
    }
  };

  void accept() {
    acceptor.async_accept([this](boost::system::error_code ec, tcp::socket socket) {
      if (ec) return;  // stopped
      counters.connections.fetch_add(1);
      std::make_shared<Session>(*this, std::move(socket))->read();
      accept();
    });
  }
};

TcpScanServer::TcpScanServer(const std::string& address, std::uint16_t port, ScanQueue& queue,
                             DecoderLimits limits, std::function<void(const Rejected&)> on_rejected)
    : impl_(std::make_unique<Impl>(queue, limits, std::move(on_rejected))) {
  boost::system::error_code ec;
  const auto ip = asio::ip::make_address(address, ec);
  if (ec) throw std::runtime_error(fmt::format("ingest.tcp_address {}: {}", address, ec.message()));
  const tcp::endpoint endpoint(ip, port);
  impl_->acceptor.open(endpoint.protocol(), ec);
  if (!ec) impl_->acceptor.set_option(tcp::acceptor::reuse_address(true), ec);
  if (!ec) impl_->acceptor.bind(endpoint, ec);
  if (!ec) impl_->acceptor.listen(asio::socket_base::max_listen_connections, ec);
  if (ec) {
    throw std::runtime_error(
        fmt::format("cannot listen for scans on {}:{}: {}", address, port, ec.message()));
  }
  impl_->address = address;
  impl_->port = impl_->acceptor.local_endpoint().port();
  impl_->accept();
  impl_->thread = std::thread([this] { impl_->context.run(); });
}

TcpScanServer::~TcpScanServer() { stop(); }

void TcpScanServer::stop() {
  if (!impl_->thread.joinable()) return;
  impl_->stopping.request_stop();  // a session blocked in push() must return for the thread to end
  asio::post(impl_->context, [this] {
    boost::system::error_code ignored;
    impl_->acceptor.close(ignored);
  });
  impl_->context.stop();
  impl_->thread.join();
}

std::uint16_t TcpScanServer::port() const { return impl_->port; }
std::string TcpScanServer::description() const {
  return fmt::format("tcp listen {}:{}", impl_->address, impl_->port);
}
const SourceCounters& TcpScanServer::counters() const { return impl_->counters; }

}  // namespace echoslice::io
