#pragma once
// One TCP connection read and written in blocking calls that end by a deadline: each public
// call of a reader starts one (start_call), and every read and write inside it shares it.
// Reads and writes are non-blocking socket calls with poll(2) between them — as cheap as a
// blocking read when the bytes are there, which is most of the time for a stream of frames —
// and only connecting runs on the io_context. A deadline passed while nothing had arrived
// leaves the connection open; the readers close it when it cut a message.

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <utility>  // boost 1.74 asio needs std::exchange before it

#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core/flat_buffer.hpp>

namespace echoslice::client::detail {

class DeadlineConnection {
 public:
  using Clock = std::chrono::steady_clock;

  explicit DeadlineConnection(std::chrono::milliseconds deadline) : deadline_(deadline) {}

  // The deadline of the reader's call now beginning: this long from now.
  void start_call() { until_ = Clock::now() + deadline_; }
  std::chrono::milliseconds deadline() const { return deadline_; }

  // Resolves and connects (TCP_NODELAY, non-blocking from then on).
  boost::system::error_code connect(const std::string& host, std::uint16_t port);
  boost::system::error_code write(std::span<const std::uint8_t> bytes);

  // Reads until at least `bytes` are buffered (one receive may bring more).
  boost::system::error_code fill(std::size_t bytes);
  // One receive into the buffer, of at most `max_bytes`: more than is buffered now.
  boost::system::error_code fill_some(std::size_t max_bytes);
  std::span<const std::uint8_t> buffered() const;
  void consume(std::size_t bytes) { buffer_.consume(bytes); }
  // Exactly `into.size()` bytes: the buffered ones first, the rest straight from the socket.
  boost::system::error_code read(std::span<std::uint8_t> into);

  bool is_open() const { return socket_.is_open(); }
  void close();
  const std::string& peer() const { return peer_; }  // "HOST:PORT" as asked for
  std::uint64_t bytes_read() const { return bytes_read_; }

 private:
  // One receive into `into`, waiting for bytes until the deadline.
  boost::system::error_code receive(std::span<std::uint8_t> into, std::size_t& got);
  // Until the socket is ready for `events` (POLLIN, POLLOUT) or the deadline passes.
  boost::system::error_code wait_for(short events);

  std::chrono::milliseconds deadline_;
  Clock::time_point until_ = Clock::now();
  boost::asio::io_context io_;
  boost::asio::ip::tcp::socket socket_{io_};
  boost::beast::flat_buffer buffer_;
  std::string peer_;
  std::uint64_t bytes_read_ = 0;
};

// A socket error met inside a message, as both readers report it: the code (eof there is
// Errc::truncated) and what happened while reading `reading`.
std::pair<boost::system::error_code, std::string> cut_inside(boost::system::error_code code,
                                                             std::string_view reading);

}  // namespace echoslice::client::detail
