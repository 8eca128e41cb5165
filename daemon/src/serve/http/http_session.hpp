#pragma once
// One HTTP connection of the daemon's server, on its own strand: requests one after the
// other (keep-alive) and their routes, or, after GET /stream.mjpg, MJPEG parts until the
// client goes (http_session_mjpeg.cpp). Apart from the acceptor (http_server.cpp) and the
// WebSocket session (websocket_session.hpp) that a GET /ws hands the socket to.

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "serve/http/http_server_state.hpp"

namespace echoslice::daemon::http_serving {

class HttpSession : public std::enable_shared_from_this<HttpSession> {
 public:
  // `counted`: within http.max_clients; otherwise the session only refuses.
  HttpSession(HttpServerState& server, tcp::socket socket, bool counted);
  ~HttpSession();

  void start();

  // Over http.max_clients: one answer, then the connection closes.
  void refuse();

 private:
  void read_request();
  void on_read(error_code ec, std::size_t);
  void bad_request(http::status status, const std::string& text);
  void handle(http::request<http::string_body> request);

  // POST /control: one command (docs/protocol.md, "Control"), answered with its reply.
  void handle_control(const http::request<http::string_body>& request);

  // GET /ws: the connection becomes a WebSocket session (frames out, commands in).
  void upgrade(http::request<http::string_body> request);

  void send_frame(const std::shared_ptr<const EncodedFrame>& frame, const char* type,
                  unsigned version, bool keep_alive);
  void send_hls_file(std::string_view name, unsigned version, bool keep_alive);
  void send_text(http::status status, std::string text, unsigned version, bool keep_alive,
                 bool allow_get = false, bool retry_later = false);
  void send(http::status status, const char* type, std::string body, unsigned version,
            bool keep_alive);
  void write(std::shared_ptr<http::response<http::string_body>> response);

  // multipart/x-mixed-replace: a part per frame, each the newest when the client has taken
  // the previous one; without Content-Length, the response ends when the connection does.
  void start_stream(unsigned version);

  // A client that goes while the stream waits for a frame is seen now, not at the next
  // frame (which may be long in coming: a finished replay). What it sends is ignored. The
  // bare socket: the stream's write timeouts are not this read's.
  void watch_for_close();

  // The connection is done: it no longer counts, and the socket closes (a write in flight
  // ends with operation_aborted). The session itself ends with the last handler holding it.
  void end_stream();

  void next_part();
  void write_part(std::shared_ptr<const EncodedFrame> frame);

  // Ends the connection after the last response: no more sending, then what the client
  // still sends (the rest of an oversized header) is read and dropped until it closes, so
  // that unread bytes do not make the kernel reset the connection before the client has
  // read the answer.
  void close();
  void drain();

  std::string peer() const;

  HttpServerState& server_;
  beast::tcp_stream stream_;
  tcp::endpoint peer_;
  bool counted_;
  const bool refusing_;  // over the limit: a 503, then the close
  beast::flat_buffer buffer_;
  std::optional<http::request_parser<http::string_body>> parser_;
  RateLimit rate_;
  std::shared_ptr<http::response<http::string_body>> response_;  // alive while written
  bool streaming_ = false;
  std::optional<http::response<http::empty_body>> stream_head_;
  std::optional<http::response_serializer<http::empty_body>> head_writer_;
  std::uint64_t sent_ = 0;  // the newest frame number sent on the stream
  std::uint64_t parts_ = 0;
  std::shared_ptr<const EncodedFrame> part_;  // alive while written
  std::string part_head_;
  std::array<char, 512> discard_{};
};

}  // namespace echoslice::daemon::http_serving
