#pragma once
// What the client's calls return: a value, or a ClientError — an error_code a program can
// test (Boost.Asio's for the socket: eof, timed_out, connection_refused, …; client::Errc for
// bytes that break the protocol) and a message that names what, where and what is accepted.
// A dropped connection is such a value, never an exception.

#include <string>
#include <type_traits>
#include <utility>
#include <variant>

#include <boost/system/error_code.hpp>

#include "echoslice/io/core/assert.hpp"

namespace echoslice::client {

// Bytes from the daemon that break docs/protocol.md; each closes the connection.
enum class Errc {
  truncated = 1,      // the connection ended inside a message
  bad_magic,          // a message that starts with no magic the reader knows
  bad_version,        // a message version this reader does not know
  bad_header_length,  // a header length other than the version's
  unknown_format,     // a pixel format code the document does not define
  oversized,          // a length above the reader's limit or the document's
  malformed,          // a message whose fields contradict each other or the document
  server_error,       // the daemon said why it closes (frame stream "ESLE"); its text follows
  bad_response,       // an HTTP answer that is not the stream asked for (status, type)
};

const boost::system::error_category& error_category();
boost::system::error_code make_error_code(Errc code);

// The peer went away (eof, reset, or the end inside a message): how a stream normally ends
// when the daemon stops, as opposed to a deadline, a refusal or bytes that break the protocol.
bool connection_ended(const boost::system::error_code& code);

struct ClientError {
  boost::system::error_code code;
  std::string message;
};

// A value or a ClientError (std::expected is C++23).
template <class T>
class [[nodiscard]] Result {
 public:
  Result(T value) : state_(std::in_place_index<0>, std::move(value)) {}  // NOLINT: implicit
  Result(ClientError error)                                              // NOLINT: implicit
      : state_(std::in_place_index<1>, std::move(error)) {}

  bool ok() const { return state_.index() == 0; }
  explicit operator bool() const { return ok(); }

  T& value() & {
    ECHOSLICE_ASSERT(ok(), "client::Result::value() on an error");
    return std::get<0>(state_);
  }
  const T& value() const& {
    ECHOSLICE_ASSERT(ok(), "client::Result::value() on an error");
    return std::get<0>(state_);
  }
  T&& value() && {
    ECHOSLICE_ASSERT(ok(), "client::Result::value() on an error");
    return std::get<0>(std::move(state_));
  }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }
  T& operator*() & { return value(); }
  const T& operator*() const& { return value(); }

  const ClientError& error() const {
    ECHOSLICE_ASSERT(!ok(), "client::Result::error() on a value");
    return std::get<1>(state_);
  }

 private:
  std::variant<T, ClientError> state_;
};

struct Success {};
using Status = Result<Success>;

}  // namespace echoslice::client

template <>
struct boost::system::is_error_code_enum<echoslice::client::Errc> : std::true_type {};
