#pragma once
// A native client of the daemon's raw frame stream (docs/protocol.md, "Raw frame stream") on
// loopback, written from the document and not from the server's code: every field read at its
// documented offset, little-endian, and every read with a deadline (a server that stops
// sending fails the test instead of hanging it).

#include <array>
#include <chrono>
#include <cstdint>
#include <cstring>
#include <optional>
#include <string>
#include <utility>  // boost 1.74 asio needs std::exchange before it
#include <vector>

#include <boost/asio.hpp>

namespace echoslice::testing {

struct StreamMessage {
  std::string magic;  // "ESLH" hello, "ESLE" error, "ESLF" frame
  std::uint16_t version = 0;
  std::uint16_t header_bytes = 0;
  std::uint8_t format = 0;  // hello and frame: 1 JPEG, 2 RGBA8
  std::string text;         // hello and error
  std::uint64_t number = 0;
  std::uint32_t width = 0;
  std::uint32_t height = 0;
  std::uint32_t scans = 0;
  double oldest_scan_time_s = 0.0;
  double newest_scan_time_s = 0.0;
  std::string payload;
};

class FrameStreamClient {
 public:
  explicit FrameStreamClient(std::uint16_t port,
                             std::optional<int> receive_buffer_bytes = std::nullopt)
      : socket_(context_) {
    namespace asio = boost::asio;
    socket_.open(asio::ip::tcp::v4());
    if (receive_buffer_bytes) {
      socket_.set_option(asio::socket_base::receive_buffer_size(*receive_buffer_bytes));
    }
    error_ = run([&](auto done) {
      socket_.async_connect({asio::ip::make_address("127.0.0.1"), port}, done);
    });
  }

  bool connected() const { return !error_; }
  const boost::system::error_code& error() const { return error_; }

  boost::system::error_code send(std::string bytes) {
    sending_ = std::move(bytes);
    return run(
        [&](auto done) { boost::asio::async_write(socket_, boost::asio::buffer(sending_), done); });
  }
  // The documented command: "ESLC", version 1, the format code, a zero byte.
  boost::system::error_code choose_format(std::uint8_t format) {
    return send(std::string("ESLC\x01\x00", 6) + static_cast<char>(format) + '\0');
  }

  // The next message, or nothing when the connection ended or the deadline passed.
  std::optional<StreamMessage> read() {
    StreamMessage m;
    std::array<std::uint8_t, 8> start{};
    if (!read_exact(start.data(), start.size())) return std::nullopt;
    m.magic.assign(reinterpret_cast<const char*>(start.data()), 4);
    m.version = static_cast<std::uint16_t>(le(start.data() + 4, 2));
    m.header_bytes = static_cast<std::uint16_t>(le(start.data() + 6, 2));
    if (m.header_bytes < 8 || m.header_bytes > 1024) return std::nullopt;
    std::vector<std::uint8_t> h(m.header_bytes);
    std::memcpy(h.data(), start.data(), 8);
    if (!read_exact(h.data() + 8, h.size() - 8)) return std::nullopt;
    std::uint64_t payload = 0;
    if (m.magic == "ESLH" && m.header_bytes == 16) {
      m.format = h[8];
      payload = le(&h[12], 4);
    } else if (m.magic == "ESLE" && m.header_bytes == 12) {
      payload = le(&h[8], 4);
    } else if (m.magic == "ESLF" && m.header_bytes == 56) {
      m.number = le(&h[8], 8);
      m.width = static_cast<std::uint32_t>(le(&h[16], 4));
      m.height = static_cast<std::uint32_t>(le(&h[20], 4));
      m.format = h[24];
      m.scans = static_cast<std::uint32_t>(le(&h[28], 4));
      m.oldest_scan_time_s = float64(&h[32]);
      m.newest_scan_time_s = float64(&h[40]);
      payload = le(&h[48], 8);
    } else {
      return std::nullopt;
    }
    if (payload > (256u << 20)) return std::nullopt;
    std::string body(payload, '\0');
    if (!read_exact(body.data(), body.size())) return std::nullopt;
    (m.magic == "ESLF" ? m.payload : m.text) = std::move(body);
    return m;
  }

  void set_timeout(std::chrono::milliseconds timeout) { timeout_ = timeout; }

 private:
  static std::uint64_t le(const std::uint8_t* at, int bytes) {
    std::uint64_t value = 0;
    for (int i = 0; i < bytes; ++i) value |= std::uint64_t{at[i]} << (8 * i);
    return value;
  }
  static double float64(const std::uint8_t* at) {
    const std::uint64_t bits = le(at, 8);
    double value;
    std::memcpy(&value, &bits, 8);
    return value;
  }

  bool read_exact(void* into, std::size_t bytes) {
    if (bytes == 0) return true;
    return !run([&](auto done) {
      boost::asio::async_read(socket_, boost::asio::buffer(into, bytes), done);
    });
  }

  template <class Start>
  boost::system::error_code run(Start&& start) {
    boost::system::error_code result = boost::asio::error::would_block;
    start([&result](boost::system::error_code ec, auto&&...) { result = ec; });
    context_.restart();
    context_.run_for(timeout_);
    if (result == boost::asio::error::would_block) {
      // The deadline: the connection is useless mid-message, so it ends here.
      boost::system::error_code ignored;
      socket_.close(ignored);
      context_.restart();
      context_.run();
      result = boost::asio::error::timed_out;
    }
    return result;
  }

  boost::asio::io_context context_;
  boost::asio::ip::tcp::socket socket_;
  boost::system::error_code error_;
  std::string sending_;
  std::chrono::milliseconds timeout_{10000};
};

}  // namespace echoslice::testing
