#pragma once
// A real WebSocket client (Boost.Beast) for the daemon's /ws on loopback: every operation
// with a deadline, so that a server that stops answering fails the test instead of hanging it.

#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <utility>  // boost 1.74 asio needs std::exchange before it

#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>

namespace echoslice::testing {

struct WebSocketMessage {
  bool text = false;
  std::string data;
  std::string error;  // empty: a message came
};

class WebSocketClient {
 public:
  // Connects and upgrades to `target` ("/ws", "/ws?token=…"); error() says why not.
  WebSocketClient(std::uint16_t port, std::string_view target) {
    namespace asio = boost::asio;
    const asio::ip::tcp::endpoint to(asio::ip::make_address("127.0.0.1"), port);
    error_ = run([&](auto done) { boost::beast::get_lowest_layer(ws_).async_connect(to, done); });
    if (error_) return;
    boost::beast::get_lowest_layer(ws_).expires_never();  // the websocket's own timeouts
    error_ = run([&](auto done) { ws_.async_handshake("127.0.0.1", std::string(target), done); });
  }

  const boost::system::error_code& error() const { return error_; }

  boost::system::error_code send_text(std::string text) {
    outgoing_ = std::move(text);
    ws_.text(true);
    return run([&](auto done) { ws_.async_write(boost::asio::buffer(outgoing_), done); });
  }

  WebSocketMessage read() {
    buffer_.consume(buffer_.size());
    WebSocketMessage message;
    if (const auto ec = run([&](auto done) { ws_.async_read(buffer_, done); })) {
      message.error = ec.message();
      return message;
    }
    message.text = ws_.got_text();
    message.data = boost::beast::buffers_to_string(buffer_.data());
    return message;
  }

 private:
  template <class Start>
  boost::system::error_code run(Start&& start) {
    boost::system::error_code result = boost::asio::error::would_block;
    start([&result](boost::system::error_code ec, auto&&...) { result = ec; });
    context_.restart();
    context_.run_for(timeout_);
    if (result == boost::asio::error::would_block) {
      boost::beast::get_lowest_layer(ws_).cancel();
      context_.restart();
      context_.run();
      return boost::asio::error::timed_out;
    }
    return result;
  }

  boost::asio::io_context context_;
  boost::beast::websocket::stream<boost::beast::tcp_stream> ws_{context_};
  boost::beast::flat_buffer buffer_;
  std::string outgoing_;
  std::chrono::seconds timeout_{30};
  boost::system::error_code error_;
};

}  // namespace echoslice::testing
