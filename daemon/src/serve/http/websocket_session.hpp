#pragma once
// A WebSocket client (GET /ws): the newest frame as a text header then a binary JPEG
// message, whenever the client has taken the previous one; commands in as text messages,
// each answered with a reply message. One strand; one write at a time, replies first, so
// a client that does not read holds only itself (its replies are bounded). Apart from the
// HTTP session, which hands it the socket of an upgraded request and ends.

#include <cstdint>
#include <deque>
#include <memory>
#include <optional>
#include <string>

#include <boost/beast/websocket.hpp>

#include "serve/http/http_server_state.hpp"

namespace echoslice::daemon::http_serving {

namespace websocket = beast::websocket;

class WebSocketSession : public std::enable_shared_from_this<WebSocketSession> {
 public:
  WebSocketSession(HttpServerState& server, tcp::socket socket, tcp::endpoint peer);
  ~WebSocketSession();

  void start(http::request<http::string_body> request);

 private:
  void read();
  void answer(bool text, const std::string& command);
  void want_frame();

  // The next write, if none is in flight: a reply, else the newest frame's header, then its
  // image right after (nothing may come between the two).
  void pump();

  // A client too far behind: the socket closes (a write in flight ends with an error; no
  // close frame, which would be a second write).
  void drop();

  void end(error_code ec);
  std::string peer() const;

  HttpServerState& server_;
  websocket::stream<beast::tcp_stream> ws_;
  tcp::endpoint peer_;
  RateLimit rate_;
  std::optional<ControlReply> authorisation_;  // why commands are refused, or none
  bool open_ = false;
  beast::flat_buffer in_;
  std::deque<std::string> replies_;
  bool writing_ = false;
  bool waiting_for_frame_ = false;
  std::shared_ptr<const EncodedFrame> next_frame_;  // the newest not yet sent
  std::shared_ptr<const EncodedFrame> frame_;       // alive while written
  std::string frame_header_;
  std::uint64_t sent_ = 0;
  std::uint64_t frames_sent_ = 0;
};

}  // namespace echoslice::daemon::http_serving
