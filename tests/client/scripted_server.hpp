#pragma once
// The other end for bad input: a TCP server on loopback that answers one connection with the
// bytes a test scripts (what the daemon's servers never send: cut messages, wrong lengths,
// silences), and the raw frame stream's messages encoded here from docs/protocol.md's tables
// ("Raw frame stream"), not from the code under test.

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <cstring>
#include <functional>
#include <mutex>
#include <string>
#include <string_view>
#include <thread>
#include <utility>  // boost 1.74 asio needs std::exchange before it

#include <boost/asio.hpp>

namespace echoslice::testing {

class ScriptedServer {
 public:
  using Socket = boost::asio::ip::tcp::socket;

  // `script` runs on the server's thread with the accepted connection, which closes when it
  // returns.
  explicit ScriptedServer(std::function<void(ScriptedServer&, Socket&)> script)
      : script_(std::move(script)) {
    namespace asio = boost::asio;
    acceptor_.open(asio::ip::tcp::v4());
    acceptor_.bind({asio::ip::make_address("127.0.0.1"), 0});
    acceptor_.listen();
    acceptor_.async_accept([this](boost::system::error_code ec, Socket socket) {
      if (!ec) script_(*this, socket);
    });
    thread_ = std::thread([this] { context_.run(); });
  }
  ~ScriptedServer() {
    release();
    boost::asio::post(context_, [this] {
      boost::system::error_code ignored;
      acceptor_.close(ignored);
    });
    thread_.join();
  }

  std::uint16_t port() const { return acceptor_.local_endpoint().port(); }

  // In a script: sends the bytes (errors ignored: the client may have given up already).
  static void send(Socket& socket, std::string_view bytes) {
    boost::system::error_code ignored;
    boost::asio::write(socket, boost::asio::buffer(bytes.data(), bytes.size()), ignored);
  }
  // In a script: holds the connection open, silent, until the test ends.
  void hold() {
    std::unique_lock lock(mutex_);
    released_cv_.wait(lock, [this] { return released_; });
  }
  void release() {
    std::lock_guard lock(mutex_);
    released_ = true;
    released_cv_.notify_all();
  }

 private:
  std::function<void(ScriptedServer&, Socket&)> script_;
  boost::asio::io_context context_;
  boost::asio::ip::tcp::acceptor acceptor_{context_};
  std::thread thread_;
  std::mutex mutex_;
  std::condition_variable released_cv_;
  bool released_ = false;
};

// Little-endian fields appended, as the document's tables give them.
inline void put(std::string& out, std::uint64_t value, int bytes) {
  for (int i = 0; i < bytes; ++i) out += static_cast<char>((value >> (8 * i)) & 0xff);
}
inline void put_f64(std::string& out, double value) {
  std::uint64_t bits;
  std::memcpy(&bits, &value, 8);
  put(out, bits, 8);
}

// Hello: "ESLH", u16 1, u16 16, u8 format, 3 zero bytes, u32 N, N bytes of text.
inline std::string hello_message(std::uint8_t format, std::string_view text,
                                 std::uint16_t header_bytes = 16) {
  std::string m = "ESLH";
  put(m, 1, 2);
  put(m, header_bytes, 2);
  put(m, format, 1);
  put(m, 0, 3);
  put(m, text.size(), 4);
  return m + std::string(text);
}

// Error: "ESLE", u16 1, u16 12, u32 N, N bytes of text.
inline std::string error_message(std::string_view text) {
  std::string m = "ESLE";
  put(m, 1, 2);
  put(m, 12, 2);
  put(m, text.size(), 4);
  return m + std::string(text);
}

struct FrameFields {
  std::uint64_t number = 1;
  std::uint32_t width = 4;
  std::uint32_t height = 2;
  std::uint8_t format = 2;  // RGBA8
  std::uint32_t scans = 3;
  double oldest_scan_time_s = 1.5;
  double newest_scan_time_s = 2.25;
  std::uint16_t version = 1;
  std::uint16_t header_bytes = 56;
};

// Frame: "ESLF", u16 1, u16 56, u64 number, u32 width, u32 height, u8 format, 3 zero bytes,
// u32 scans, f64 oldest, f64 newest, u64 P; then the payload (`payload_bytes` may lie).
inline std::string frame_header_message(const FrameFields& f, std::uint64_t payload_bytes) {
  std::string m = "ESLF";
  put(m, f.version, 2);
  put(m, f.header_bytes, 2);
  put(m, f.number, 8);
  put(m, f.width, 4);
  put(m, f.height, 4);
  put(m, f.format, 1);
  put(m, 0, 3);
  put(m, f.scans, 4);
  put_f64(m, f.oldest_scan_time_s);
  put_f64(m, f.newest_scan_time_s);
  put(m, payload_bytes, 8);
  return m;
}

}  // namespace echoslice::testing
