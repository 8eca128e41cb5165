// MjpegReader: the HTTP response head and each multipart part parsed from the bytes as
// docs/protocol.md ("MJPEG") shows them; header names compared case-insensitively (RFC 9110).

#include "echoslice/client/mjpeg_reader.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <span>
#include <utility>

#include <fmt/format.h>
#include <boost/asio/error.hpp>

#include "deadline_connection.hpp"

namespace echoslice::client {

namespace {

using boost::system::error_code;

constexpr std::string_view kCrLf = "\r\n";
constexpr std::string_view kBlankLine = "\r\n\r\n";
constexpr std::size_t kReceiveBytes = 64 * 1024;

ClientError malformed(std::string message) { return {make_error_code(Errc::malformed), message}; }

// For messages: the text as it came, unprintable bytes as \xNN, at most 80 characters.
std::string quoted(std::string_view text) {
  std::string out;
  for (const char c : text.substr(0, 80)) {
    if (std::isprint(static_cast<unsigned char>(c))) {
      out += c;
    } else {
      out += fmt::format("\\x{:02x}", static_cast<unsigned char>(c));
    }
  }
  return '"' + out + (text.size() > 80 ? "…\"" : "\"");
}

// RFC 9110's token: what a field name is made of.
bool is_token(std::string_view name) {
  return !name.empty() && std::all_of(name.begin(), name.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) ||
           std::string_view("!#$%&'*+-.^_`|~").find(c) != std::string_view::npos;
  });
}

bool same_name(std::string_view a, std::string_view b) {
  return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](char x, char y) {
           return std::tolower(static_cast<unsigned char>(x)) ==
                  std::tolower(static_cast<unsigned char>(y));
         });
}

std::string_view trimmed(std::string_view text) {
  const auto first = text.find_first_not_of(" \t");
  if (first == std::string_view::npos) return {};
  return text.substr(first, text.find_last_not_of(" \t") - first + 1);
}

// The whole of `text` as a number, or nothing.
template <class T>
std::optional<T> number(std::string_view text) {
  T value{};
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc{} || end != text.data() + text.size()) return std::nullopt;
  return value;
}

// Header lines ("Name: value") after the first line, one at a time.
template <class Take>
Status each_field(std::string_view lines, Take&& take) {
  while (!lines.empty()) {
    const auto end = lines.find(kCrLf);
    const std::string_view line = lines.substr(0, end);
    lines = end == std::string_view::npos ? std::string_view{} : lines.substr(end + 2);
    const auto colon = line.find(':');
    if (colon == std::string_view::npos || !is_token(line.substr(0, colon))) {
      return malformed(fmt::format("header line {} (expected NAME: VALUE)", quoted(line)));
    }
    if (auto taken = take(line.substr(0, colon), trimmed(line.substr(colon + 1))); !taken) {
      return taken;
    }
  }
  return Success{};
}

}  // namespace

Status parse_mjpeg_part_head(std::string_view head, std::string_view boundary, MjpegPart& part) {
  const auto first_end = std::min(head.find(kCrLf), head.size());
  const std::string delimiter = "--" + std::string(boundary);
  if (trimmed(head.substr(0, first_end)) != delimiter) {
    return malformed(fmt::format("a part starts {} (expected \"{}\")",
                                 quoted(head.substr(0, first_end)), delimiter));
  }
  part.content_type.clear();
  part.number.reset();
  part.oldest_scan_time_s.reset();
  part.newest_scan_time_s.reset();
  part.settings_version.reset();
  std::optional<std::uint64_t> length;
  const auto bad = [](std::string_view name, std::string_view value, const char* accepted) {
    return malformed(fmt::format("{}: {} (must be {})", name, quoted(value), accepted));
  };
  auto fields =
      each_field(first_end + 2 <= head.size() ? head.substr(first_end + 2) : std::string_view{},
                 [&](std::string_view name, std::string_view value) -> Status {
                   if (same_name(name, "Content-Type")) {
                     part.content_type = value;
                   } else if (same_name(name, "Content-Length")) {
                     length = number<std::uint64_t>(value);
                     if (!length) return bad(name, value, "a byte count");
                   } else if (same_name(name, "X-Frame-Number")) {
                     part.number = number<std::uint64_t>(value);
                     if (!part.number) return bad(name, value, "a frame number");
                   } else if (same_name(name, "X-Scan-Time-Range")) {
                     const auto space = value.find(' ');
                     part.oldest_scan_time_s = number<double>(value.substr(0, space));
                     if (space != std::string_view::npos) {
                       part.newest_scan_time_s = number<double>(trimmed(value.substr(space)));
                     }
                     if (!part.oldest_scan_time_s || !part.newest_scan_time_s) {
                       part.oldest_scan_time_s.reset();
                       part.newest_scan_time_s.reset();
                       return bad(name, value, "two times in seconds, OLDEST NEWEST");
                     }
                   } else if (same_name(name, "X-Settings-Version")) {
                     part.settings_version = number<std::uint64_t>(value);
                     if (!part.settings_version) return bad(name, value, "a version number");
                   }
                   return Success{};
                 });
  if (!fields) return fields;
  if (!length) return malformed("a part without Content-Length (the stream's parts carry one)");
  part.content_length = *length;
  return Success{};
}

struct MjpegReader::Impl {
  explicit Impl(const MjpegOptions& o) : options(o), connection(o.deadline) {}

  MjpegOptions options;
  detail::DeadlineConnection connection;
  std::string boundary;
  std::uint64_t part_at = 0;

  std::string_view text() const {
    const auto bytes = connection.buffered();
    return {reinterpret_cast<const char*>(bytes.data()), bytes.size()};
  }

  ClientError fail(error_code code, const std::string& what) {
    connection.close();
    return {code, fmt::format("MJPEG {}{} stream byte {}: {}; closing", connection.peer(),
                              options.target, part_at, what)};
  }
  ClientError fail(const ClientError& error) { return fail(error.code, error.message); }
  ClientError cut(error_code code, std::string_view reading) {
    auto [cut_code, what] = detail::cut_inside(code, reading);
    return fail(cut_code, what);
  }

  // Buffers up to and including the blank line that ends a head; its length without it.
  Result<std::size_t> read_head(std::string_view reading) {
    for (;;) {
      if (const auto end = text().find(kBlankLine); end != std::string_view::npos) return end;
      if (text().size() > options.max_head_bytes + kBlankLine.size()) {
        return fail(make_error_code(Errc::oversized),
                    fmt::format("{} longer than {} bytes", reading, options.max_head_bytes));
      }
      if (const error_code ec = connection.fill_some(kReceiveBytes)) return cut(ec, reading);
    }
  }

  Status read_response_head() {
    auto end = read_head("the response head");
    if (!end) return end.error();
    const std::string_view head = text().substr(0, *end);
    const auto line_end = std::min(head.find(kCrLf), head.size());
    const std::string_view status_line = head.substr(0, line_end);
    // "HTTP/1.1 200 OK"
    const auto space = status_line.find(' ');
    const auto status = space == std::string_view::npos
                            ? std::nullopt
                            : number<unsigned>(status_line.substr(space + 1, 3));
    if (!status_line.starts_with("HTTP/1.") || !status) {
      return fail(make_error_code(Errc::bad_response),
                  fmt::format("not an HTTP response: {}", quoted(status_line)));
    }
    std::string content_type;
    auto fields = each_field(line_end + 2 <= head.size() ? head.substr(line_end + 2) : "",
                             [&](std::string_view name, std::string_view value) -> Status {
                               if (same_name(name, "Content-Type")) content_type = value;
                               return Success{};
                             });
    if (!fields) return fail(fields.error());
    connection.consume(*end + kBlankLine.size());
    if (*status != 200) {
      // What the server said, where it came with the head (a 503's "too many clients").
      return fail(make_error_code(Errc::bad_response),
                  fmt::format("{} (expected 200){}", quoted(status_line.substr(space + 1)),
                              text().empty() ? "" : ": " + quoted(trimmed(text()))));
    }
    const std::string lower = [&] {
      std::string out(content_type);
      for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
      return out;
    }();
    const auto at = lower.find("boundary=");
    if (!lower.starts_with("multipart/x-mixed-replace") || at == std::string::npos) {
      return fail(make_error_code(Errc::bad_response),
                  fmt::format("Content-Type {} (expected multipart/x-mixed-replace; boundary=…)",
                              quoted(content_type)));
    }
    std::string_view value = std::string_view(content_type).substr(at + 9);
    value = value.substr(0, value.find(';'));
    value = trimmed(value);
    if (value.size() >= 2 && value.front() == '"' && value.back() == '"') {
      value = value.substr(1, value.size() - 2);
    }
    if (value.empty()) {
      return fail(make_error_code(Errc::bad_response),
                  fmt::format("Content-Type {} names no boundary", quoted(content_type)));
    }
    boundary = value;
    return Success{};
  }

  Status read_part(MjpegPart& part) {
    if (!connection.is_open()) {
      return ClientError{boost::asio::error::not_connected,
                         fmt::format("MJPEG {}: the connection is closed", connection.peer())};
    }
    // The CRLF after the previous part belongs to the next delimiter (RFC 2046); skip any.
    std::size_t skipped = 0;
    for (;;) {
      while (text().starts_with(kCrLf)) {
        connection.consume(kCrLf.size());
        skipped += kCrLf.size();
      }
      part_at = connection.bytes_read() - text().size();
      const std::string close = "--" + boundary + "--";
      if (text().size() >= close.size() && text().starts_with(close)) {
        return fail(boost::asio::error::eof, "the server ended the stream (close-delimiter)");
      }
      if (text().find(kBlankLine) != std::string_view::npos || text().size() > 1) break;
      if (const error_code ec = connection.fill_some(kReceiveBytes)) {
        if (text().empty() && ec == boost::asio::error::timed_out) {
          return ClientError{ec, fmt::format("MJPEG {}: no part within {} ms", connection.peer(),
                                             options.deadline.count())};
        }
        if (text().empty() && ec == boost::asio::error::eof) {
          return fail(ec, "the server closed the connection");
        }
        return cut(ec, "a part's head");
      }
    }
    auto end = read_head("a part's head");
    if (!end) return end.error();
    if (auto parsed = parse_mjpeg_part_head(text().substr(0, *end), boundary, part); !parsed) {
      return fail(parsed.error());
    }
    if (part.content_length > options.max_part_bytes) {
      return fail(make_error_code(Errc::oversized),
                  fmt::format("Content-Length {} (this reader takes at most {} bytes)",
                              part.content_length, options.max_part_bytes));
    }
    connection.consume(*end + kBlankLine.size());
    part.jpeg.resize(part.content_length);
    if (const error_code ec = connection.read(part.jpeg)) return cut(ec, "a part's JPEG");
    if (const error_code ec = connection.fill(kCrLf.size())) return cut(ec, "a part's end");
    if (!text().starts_with(kCrLf)) {
      return fail(make_error_code(Errc::malformed),
                  fmt::format("{} after a part's {} bytes (expected CRLF: Content-Length is wrong)",
                              quoted(text().substr(0, 2)), part.content_length));
    }
    connection.consume(kCrLf.size());
    part.wire_bytes = skipped + *end + kBlankLine.size() + part.content_length + kCrLf.size();
    return Success{};
  }
};

MjpegReader::MjpegReader(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
MjpegReader::MjpegReader(MjpegReader&&) noexcept = default;
MjpegReader& MjpegReader::operator=(MjpegReader&&) noexcept = default;
MjpegReader::~MjpegReader() = default;

Result<MjpegReader> MjpegReader::connect(const std::string& host, std::uint16_t port,
                                         const MjpegOptions& options) {
  auto impl = std::make_unique<Impl>(options);
  impl->connection.start_call();  // connecting, the request and the head share one deadline
  if (const error_code ec = impl->connection.connect(host, port)) {
    return ClientError{ec, fmt::format("MJPEG {}:{}{}: cannot connect: {}", host, port,
                                       options.target, ec.message())};
  }
  std::string request = fmt::format(
      "GET {} HTTP/1.1\r\nHost: {}\r\nAccept: multipart/x-mixed-replace\r\n", options.target, host);
  if (!options.token.empty()) request += fmt::format("Authorization: Bearer {}\r\n", options.token);
  request += "\r\n";
  if (const error_code ec = impl->connection.write(
          {reinterpret_cast<const std::uint8_t*>(request.data()), request.size()})) {
    return impl->fail(ec, "cannot send the request: " + ec.message());
  }
  if (auto head = impl->read_response_head(); !head) return head.error();
  return MjpegReader(std::move(impl));
}

const std::string& MjpegReader::boundary() const { return impl_->boundary; }

Status MjpegReader::next_part(MjpegPart& part) {
  impl_->connection.start_call();
  return impl_->read_part(part);
}

Result<MjpegPart> MjpegReader::next_part() {
  MjpegPart part;
  impl_->connection.start_call();
  if (auto read = impl_->read_part(part); !read) return read.error();
  return part;
}

bool MjpegReader::is_open() const { return impl_->connection.is_open(); }
void MjpegReader::close() { impl_->connection.close(); }
std::uint64_t MjpegReader::bytes_read() const { return impl_->connection.bytes_read(); }
const std::string& MjpegReader::peer() const { return impl_->connection.peer(); }

}  // namespace echoslice::client
