// FrameStreamReader: the raw frame stream's messages read off a DeadlineConnection, checked
// by the decoders of frame_stream_messages.cpp; every error names the peer and the stream byte
// where the message began.

#include "echoslice/client/frame_stream_reader.hpp"

#include <string>
#include <string_view>
#include <utility>

#include <fmt/format.h>
#include <boost/asio/error.hpp>

#include "deadline_connection.hpp"

namespace echoslice::client {

using boost::system::error_code;

struct FrameStreamReader::Impl {
  explicit Impl(const FrameStreamOptions& o) : options(o), connection(o.deadline) {}

  FrameStreamOptions options;
  detail::DeadlineConnection connection;
  Hello hello;
  std::uint64_t message_at = 0;  // the stream byte where the message being read began

  ClientError fail(error_code code, const std::string& what) {
    connection.close();
    return {code, fmt::format("frame stream {} stream byte {}: {}; closing", connection.peer(),
                              message_at, what)};
  }
  ClientError fail(const ClientError& error) { return fail(error.code, error.message); }

  // A socket error inside a message: the end there is Errc::truncated.
  ClientError cut(error_code code, std::string_view reading) {
    auto [cut_code, what] = detail::cut_inside(code, reading);
    return fail(cut_code, what);
  }

  // The next message's start and fixed header, buffered; its kind.
  Result<MessageStart> read_start() {
    if (!connection.is_open()) {
      return ClientError{
          boost::asio::error::not_connected,
          fmt::format("frame stream {}: the connection is closed", connection.peer())};
    }
    message_at = connection.bytes_read() - connection.buffered().size();
    if (const error_code ec = connection.fill(kMessageStartBytes)) {
      if (connection.buffered().empty() && ec == boost::asio::error::timed_out) {
        // Nothing of a message yet: the connection stays usable.
        return ClientError{ec, fmt::format("frame stream {}: no message within {} ms",
                                           connection.peer(), options.deadline.count())};
      }
      if (connection.buffered().empty() && ec == boost::asio::error::eof) {
        return fail(ec, "the server closed the connection");
      }
      return cut(ec, "a message's start");
    }
    auto start = decode_message_start(connection.buffered());
    if (!start) return fail(start.error());
    if (const error_code ec = connection.fill(start->header_bytes)) return cut(ec, "a header");
    return start;
  }

  // An error's or hello's text, after its header was consumed.
  Result<std::string> read_text(std::uint32_t bytes, std::string_view reading) {
    std::string text(bytes, '\0');
    if (const error_code ec =
            connection.read({reinterpret_cast<std::uint8_t*>(text.data()), text.size()})) {
      return cut(ec, reading);
    }
    return text;
  }

  // The server's "ESLE": its text becomes the error.
  ClientError server_error() {
    auto text_bytes = decode_error_header(connection.buffered());
    if (!text_bytes) return fail(text_bytes.error());
    connection.consume(kErrorHeaderBytes);
    auto text = read_text(*text_bytes, "an error's text");
    if (!text) return text.error();
    return fail(make_error_code(Errc::server_error), "the server says: " + *text);
  }

  Status read_hello() {
    auto start = read_start();
    if (!start) return start.error();
    if (start->kind == MessageKind::Error) return server_error();
    if (start->kind != MessageKind::Hello) {
      return fail(make_error_code(Errc::malformed), "a frame before the hello");
    }
    auto header = decode_hello_header(connection.buffered());
    if (!header) return fail(header.error());
    connection.consume(kHelloHeaderBytes);
    auto text = read_text(header->text_bytes, "the hello's text");
    if (!text) return text.error();
    hello = {header->format, std::move(*text)};
    return Success{};
  }

  Result<FrameHeader> read_frame(std::vector<std::uint8_t>& payload) {
    auto start = read_start();
    if (!start) return start.error();
    if (start->kind == MessageKind::Error) return server_error();
    if (start->kind == MessageKind::Hello) {
      return fail(make_error_code(Errc::malformed), "a second hello");
    }
    auto header = decode_frame_header(connection.buffered());
    if (!header) return fail(header.error());
    if (auto fits = check_payload(*header, options.max_payload_bytes); !fits) {
      return fail(fits.error());
    }
    connection.consume(kFrameHeaderBytes);
    payload.resize(header->payload_bytes);
    if (const error_code ec = connection.read(payload)) {
      return cut(ec, fmt::format("frame {}'s payload", header->number));
    }
    return header;
  }
};

FrameStreamReader::FrameStreamReader(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
FrameStreamReader::FrameStreamReader(FrameStreamReader&&) noexcept = default;
FrameStreamReader& FrameStreamReader::operator=(FrameStreamReader&&) noexcept = default;
FrameStreamReader::~FrameStreamReader() = default;

Result<FrameStreamReader> FrameStreamReader::connect(const std::string& host, std::uint16_t port,
                                                     const FrameStreamOptions& options) {
  auto impl = std::make_unique<Impl>(options);
  impl->connection.start_call();  // connecting and the hello share one deadline
  if (const error_code ec = impl->connection.connect(host, port)) {
    return ClientError{
        ec, fmt::format("frame stream {}:{}: cannot connect: {}", host, port, ec.message())};
  }
  if (auto hello = impl->read_hello(); !hello) return hello.error();
  return FrameStreamReader(std::move(impl));
}

const Hello& FrameStreamReader::hello() const { return impl_->hello; }

Status FrameStreamReader::choose_format(PixelFormat format) {
  const auto command = encode_format_command(format);
  impl_->connection.start_call();
  if (const error_code ec = impl_->connection.write(command)) {
    impl_->connection.close();
    return ClientError{ec, fmt::format("frame stream {}: cannot send the command for {}: {}",
                                       peer(), to_string(format), ec.message())};
  }
  return Success{};
}

Result<FrameHeader> FrameStreamReader::next_frame(std::vector<std::uint8_t>& payload) {
  impl_->connection.start_call();
  return impl_->read_frame(payload);
}

Result<StreamFrame> FrameStreamReader::next_frame() {
  StreamFrame frame;
  impl_->connection.start_call();
  auto header = impl_->read_frame(frame.payload);
  if (!header) return header.error();
  frame.header = *header;
  return frame;
}

bool FrameStreamReader::is_open() const { return impl_->connection.is_open(); }
void FrameStreamReader::close() { impl_->connection.close(); }
std::uint64_t FrameStreamReader::bytes_read() const { return impl_->connection.bytes_read(); }
const std::string& FrameStreamReader::peer() const { return impl_->connection.peer(); }

}  // namespace echoslice::client
