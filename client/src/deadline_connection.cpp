// Blocking reads and writes that end by a deadline (deadline_connection.hpp).

#include "deadline_connection.hpp"

#include <poll.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <limits>

#include <fmt/format.h>
#include <boost/asio/connect.hpp>

#include "echoslice/client/client_result.hpp"

namespace echoslice::client::detail {

namespace asio = boost::asio;
using asio::ip::tcp;
using boost::system::error_code;

error_code DeadlineConnection::connect(const std::string& host, std::uint16_t port) {
  peer_ = host + ":" + std::to_string(port);
  // Resolving and connecting are asynchronous on the io_context, run until the deadline.
  tcp::resolver resolver(io_);
  bool done = false;
  error_code result;
  resolver.async_resolve(
      host, std::to_string(port), [&](error_code ec, const tcp::resolver::results_type& endpoints) {
        if (ec) {
          done = true;
          result = ec;
          return;
        }
        asio::async_connect(socket_, endpoints, [&](error_code e, const tcp::endpoint&) {
          done = true;
          result = e;
        });
      });
  io_.restart();
  io_.run_until(until_);
  if (!done) {
    // Cancelled, the operations still complete (aborted): their handlers must run before
    // the locals they write go away.
    resolver.cancel();
    error_code ignored;
    socket_.close(ignored);
    io_.restart();
    io_.run();
    return asio::error::timed_out;
  }
  if (!result) {
    socket_.set_option(tcp::no_delay(true), result);
    if (!result) socket_.non_blocking(true, result);
  }
  if (result) close();
  return result;
}

error_code DeadlineConnection::wait_for(short events) {
  for (;;) {
    const auto left = std::chrono::ceil<std::chrono::milliseconds>(until_ - Clock::now());
    if (left.count() <= 0) return asio::error::timed_out;
    pollfd descriptor{socket_.native_handle(), events, 0};
    const int ready = ::poll(
        &descriptor, 1,
        static_cast<int>(std::min<long long>(left.count(), std::numeric_limits<int>::max())));
    if (ready > 0) return {};  // ready, or an error the next socket call reports
    if (ready < 0 && errno != EINTR) return {errno, boost::system::system_category()};
  }
}

error_code DeadlineConnection::receive(std::span<std::uint8_t> into, std::size_t& got) {
  got = 0;
  if (!socket_.is_open()) return asio::error::not_connected;
  for (;;) {
    error_code ec;
    got = socket_.read_some(asio::buffer(into.data(), into.size()), ec);
    if (ec != asio::error::would_block) {
      bytes_read_ += got;
      return ec;
    }
    if (const error_code waited = wait_for(POLLIN)) return waited;
  }
}

error_code DeadlineConnection::write(std::span<const std::uint8_t> bytes) {
  if (!socket_.is_open()) return asio::error::not_connected;
  while (!bytes.empty()) {
    error_code ec;
    const std::size_t sent = socket_.write_some(asio::buffer(bytes.data(), bytes.size()), ec);
    bytes = bytes.subspan(sent);
    if (ec == asio::error::would_block) {
      if (const error_code waited = wait_for(POLLOUT)) return waited;
    } else if (ec) {
      return ec;
    }
  }
  return {};
}

error_code DeadlineConnection::fill_some(std::size_t max_bytes) {
  const auto space = buffer_.prepare(max_bytes);
  std::size_t got = 0;
  const error_code ec = receive({static_cast<std::uint8_t*>(space.data()), space.size()}, got);
  buffer_.commit(got);
  return got > 0 ? error_code{} : ec;
}

error_code DeadlineConnection::fill(std::size_t bytes) {
  constexpr std::size_t kReceive = 64 * 1024;
  while (buffer_.size() < bytes) {
    if (const error_code ec = fill_some(std::max(kReceive, bytes - buffer_.size()))) return ec;
  }
  return {};
}

std::span<const std::uint8_t> DeadlineConnection::buffered() const {
  const auto data = buffer_.cdata();
  return {static_cast<const std::uint8_t*>(data.data()), data.size()};
}

error_code DeadlineConnection::read(std::span<std::uint8_t> into) {
  const std::size_t from_buffer = std::min(into.size(), buffer_.size());
  if (from_buffer > 0) std::memcpy(into.data(), buffered().data(), from_buffer);
  buffer_.consume(from_buffer);
  into = into.subspan(from_buffer);
  while (!into.empty()) {
    std::size_t got = 0;
    if (const error_code ec = receive(into, got); ec && got == 0) return ec;
    into = into.subspan(got);
  }
  return {};
}

void DeadlineConnection::close() {
  error_code ignored;
  socket_.shutdown(tcp::socket::shutdown_both, ignored);
  socket_.close(ignored);
}

std::pair<boost::system::error_code, std::string> cut_inside(boost::system::error_code code,
                                                             std::string_view reading) {
  if (code == asio::error::eof) {
    return {make_error_code(Errc::truncated),
            fmt::format("the connection ended inside {}", reading)};
  }
  return {code, fmt::format("{} while reading {}", code.message(), reading)};
}

}  // namespace echoslice::client::detail
