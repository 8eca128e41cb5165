#pragma once
// A real HTTP client for the daemon's endpoints on loopback (Boost.Beast): one connection,
// every operation with a deadline (a server that stops answering fails the test instead of
// hanging it), and an MJPEG reader that splits multipart/x-mixed-replace into its parts.

#include <cctype>
#include <chrono>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <utility>  // boost 1.74 asio needs std::exchange before it

#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>

namespace echoslice::testing {

struct HttpReply {
  unsigned status = 0;
  std::map<std::string, std::string> headers;  // names lower case
  std::string body;
  std::string error;  // empty: a reply came
};

struct MjpegPart {
  std::map<std::string, std::string> headers;  // names lower case
  std::string jpeg;
};

class HttpClient {
 public:
  explicit HttpClient(std::uint16_t port, std::optional<int> receive_buffer_bytes = std::nullopt) {
    namespace asio = boost::asio;
    if (receive_buffer_bytes) {
      stream_.socket().open(asio::ip::tcp::v4());
      stream_.socket().set_option(asio::socket_base::receive_buffer_size(*receive_buffer_bytes));
    }
    const asio::ip::tcp::endpoint to(asio::ip::make_address("127.0.0.1"), port);
    error_ = run([&](auto done) { stream_.async_connect(to, done); });
  }

  bool connected() const { return !error_; }

  // Sends bytes as they are (malformed requests too).
  boost::system::error_code send(std::string bytes) {
    request_ = std::move(bytes);
    return run(
        [&](auto done) { boost::asio::async_write(stream_, boost::asio::buffer(request_), done); });
  }
  boost::system::error_code send_get(std::string_view target) {
    return send("GET " + std::string(target) + " HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n");
  }

  // One whole response (Content-Length or close-delimited).
  HttpReply read_reply() {
    namespace http = boost::beast::http;
    http::response_parser<http::string_body> parser;
    parser.body_limit(64u << 20);
    HttpReply reply;
    if (const auto ec = run([&](auto done) { http::async_read(stream_, buffer_, parser, done); })) {
      reply.error = ec.message();
      return reply;
    }
    const auto& message = parser.get();
    reply.status = message.result_int();
    for (const auto& field : message)
      reply.headers[lower(field.name_string())] = std::string(field.value());
    reply.body = message.body();
    return reply;
  }

  HttpReply get(std::string_view target) {
    if (const auto ec = send_get(target)) return HttpReply{0, {}, {}, ec.message()};
    return read_reply();
  }

  // POST with a JSON body; `extra_headers` are whole lines ("Authorization: Bearer …").
  HttpReply post(std::string_view target, std::string_view body,
                 std::string_view extra_headers = {}) {
    std::string request =
        "POST " + std::string(target) + " HTTP/1.1\r\nHost: 127.0.0.1\r\n" +
        "Content-Type: application/json\r\nContent-Length: " + std::to_string(body.size()) + "\r\n";
    if (!extra_headers.empty()) request += std::string(extra_headers) + "\r\n";
    request += "\r\n" + std::string(body);
    if (const auto ec = send(std::move(request))) return HttpReply{0, {}, {}, ec.message()};
    return read_reply();
  }

  // After send_get("/stream.mjpg"): the response's header (status, content type).
  HttpReply read_stream_head() {
    namespace http = boost::beast::http;
    head_parser_.emplace();
    HttpReply reply;
    if (const auto ec = run(
            [&](auto done) { http::async_read_header(stream_, buffer_, *head_parser_, done); })) {
      reply.error = ec.message();
      return reply;
    }
    const auto& message = head_parser_->get();
    reply.status = message.result_int();
    for (const auto& field : message)
      reply.headers[lower(field.name_string())] = std::string(field.value());
    return reply;
  }

  // The next part: "--BOUNDARY\r\n", its header lines, a blank line, Content-Length bytes
  // and "\r\n". None when the stream broke or the deadline passed.
  std::optional<MjpegPart> read_part(std::string_view boundary) {
    const std::string delimiter = "--" + std::string(boundary) + "\r\n";
    std::size_t header_end = std::string::npos;
    while ((header_end = pending().find("\r\n\r\n")) == std::string::npos) {
      if (!fill()) return std::nullopt;
    }
    const std::string head(pending().substr(0, header_end + 2));
    if (head.compare(0, delimiter.size(), delimiter) != 0) return std::nullopt;
    MjpegPart part;
    std::size_t at = delimiter.size();
    while (at < head.size()) {
      const std::size_t end = head.find("\r\n", at);
      const std::string line = head.substr(at, end - at);
      const std::size_t colon = line.find(':');
      if (colon != std::string::npos) {
        part.headers[lower(line.substr(0, colon))] =
            line.substr(line.find_first_not_of(' ', colon + 1));
      }
      at = end + 2;
    }
    const auto length = part.headers.find("content-length");
    if (length == part.headers.end()) return std::nullopt;
    const std::size_t bytes = std::stoul(length->second);
    while (pending().size() < header_end + 4 + bytes + 2) {
      if (!fill()) return std::nullopt;
    }
    part.jpeg = std::string(pending().substr(header_end + 4, bytes));
    if (pending().substr(header_end + 4 + bytes, 2) != "\r\n") return std::nullopt;
    buffer_.consume(header_end + 4 + bytes + 2);
    return part;
  }

  void set_timeout(std::chrono::seconds timeout) { timeout_ = timeout; }

  // Reads until at least `bytes` have arrived since the stream head (false: it broke).
  bool read_at_least(std::size_t bytes) {
    while (pending().size() < bytes) {
      if (!fill()) return false;
    }
    return true;
  }
  // Ends the connection as a killed client's kernel does: a reset, whatever was in flight.
  void reset_connection() {
    boost::system::error_code ignored;
    stream_.socket().set_option(boost::asio::socket_base::linger(true, 0), ignored);
    stream_.socket().close(ignored);
  }

 private:
  template <class Start>
  boost::system::error_code run(Start&& start) {
    boost::system::error_code result = boost::asio::error::would_block;
    stream_.expires_after(timeout_);
    start([&result](boost::system::error_code ec, auto&&...) { result = ec; });
    context_.restart();
    context_.run();
    return result;
  }

  std::string_view pending() const {
    const auto data = buffer_.cdata();
    return {static_cast<const char*>(data.data()), data.size()};
  }

  bool fill() {
    std::size_t got = 0;
    const auto ec = run([&](auto done) {
      stream_.async_read_some(buffer_.prepare(64 * 1024),
                              [&got, done](boost::system::error_code e, std::size_t n) mutable {
                                got = n;
                                done(e);
                              });
    });
    buffer_.commit(got);
    return !ec || got > 0;
  }

  template <class Text>
  static std::string lower(const Text& text) {
    std::string out(text.data(), text.size());
    for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return out;
  }

  boost::asio::io_context context_;
  boost::beast::tcp_stream stream_{context_};
  boost::beast::flat_buffer buffer_;
  std::string request_;
  std::optional<boost::beast::http::response_parser<boost::beast::http::empty_body>> head_parser_;
  std::chrono::seconds timeout_{30};
  boost::system::error_code error_;
};

}  // namespace echoslice::testing
