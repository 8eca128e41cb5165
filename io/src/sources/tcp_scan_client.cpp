#include "echoslice/io/sources/tcp_scan_client.hpp"

#include <atomic>
#include <mutex>
#include <utility>  // boost 1.74 asio needs std::exchange before it

#include <fmt/format.h>
#include <boost/asio.hpp>

#include "echoslice/io/sources/source_thread.hpp"
#include "stream_ingest.hpp"

namespace echoslice::io {

namespace asio = boost::asio;
using asio::ip::tcp;

struct TcpScanClient::Impl {
  TcpClientOptions options;
  ScanQueue& queue;
  std::function<void(const Rejected&)> on_rejected;
  SourceCounters counters;
  asio::io_context context;
  tcp::resolver resolver{context};
  tcp::socket socket{context};
  asio::steady_timer retry{context};
  std::unique_ptr<FrameDecoder> decoder;
  std::array<std::uint8_t, 64 * 1024> buffer{};
  std::atomic<bool> is_connected{false};
  mutable std::mutex state_mutex;
  std::string last_error = "not tried yet";
  SourceThread thread;  // runs the context; its token ends a push blocked on a full queue

  Impl(TcpClientOptions o, ScanQueue& q, std::function<void(const Rejected&)> report)
      : options(std::move(o)), queue(q), on_rejected(std::move(report)) {}

  void set_error(const std::string& error) {
    std::lock_guard lock(state_mutex);
    last_error = error;
  }

  void connect() {
    resolver.async_resolve(
        options.host, std::to_string(options.port),
        [this](boost::system::error_code ec, const tcp::resolver::results_type& endpoints) {
          if (ec)
            return again(ec, fmt::format("cannot resolve {}: {}", options.host, ec.message()));
          asio::async_connect(
              socket, endpoints, [this](boost::system::error_code e, const tcp::endpoint&) {
                if (e) return again(e, e.message());
                counters.connections.fetch_add(1);
                is_connected.store(true);
                decoder = std::make_unique<FrameDecoder>(options.limits);  // a fresh stream
                read();
              });
        });
  }

  void again(boost::system::error_code ec, const std::string& error) {
    if (ec == asio::error::operation_aborted) return;  // stopping
    set_error(error);
    is_connected.store(false);
    boost::system::error_code ignored;
    socket.close(ignored);
    retry.expires_after(options.reconnect_interval);
    retry.async_wait([this](boost::system::error_code waited) {
      if (!waited) connect();
    });
  }

  void read() {
    socket.async_read_some(asio::buffer(buffer), [this](boost::system::error_code ec,
                                                        std::size_t n) {
      if (n > 0 && !detail::ingest_bytes(*decoder, std::span(buffer.data(), n), queue, counters,
                                         on_rejected, thread.token())) {
        return;  // shutting down
      }
      if (ec) {
        detail::end_stream(*decoder, counters, on_rejected);
        return again(ec, ec == asio::error::eof ? std::string("the server closed the connection")
                                                : ec.message());
      }
      read();
    });
  }
};

TcpScanClient::TcpScanClient(TcpClientOptions options, ScanQueue& queue,
                             std::function<void(const Rejected&)> on_rejected)
    : impl_(std::make_unique<Impl>(std::move(options), queue, std::move(on_rejected))) {
  impl_->connect();
  impl_->thread.start([this](std::stop_token) { impl_->context.run(); },
                      [this] { impl_->context.stop(); });
}

TcpScanClient::~TcpScanClient() { stop(); }

void TcpScanClient::stop() { impl_->thread.stop(); }

std::string TcpScanClient::description() const {
  std::lock_guard lock(impl_->state_mutex);
  return fmt::format(
      "tcp connect {}:{} ({})", impl_->options.host, impl_->options.port,
      impl_->is_connected.load() ? std::string("connected") : "connecting: " + impl_->last_error);
}

const SourceCounters& TcpScanClient::counters() const { return impl_->counters; }
bool TcpScanClient::connected() const { return impl_->is_connected.load(); }

}  // namespace echoslice::io
