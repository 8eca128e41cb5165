// The client's error category: names for the protocol violations of client::Errc.

#include "echoslice/client/client_result.hpp"

#include <boost/asio/error.hpp>

namespace echoslice::client {

namespace {

// Boost 1.74's error_category has a protected non-virtual destructor by design (categories are
// never deleted through it), which -Wnon-virtual-dtor flags all the same.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wnon-virtual-dtor"
class Category final : public boost::system::error_category {
 public:
  const char* name() const noexcept override { return "echoslice.client"; }
  std::string message(int code) const override {
    switch (static_cast<Errc>(code)) {
      case Errc::truncated:
        return "the connection ended inside a message";
      case Errc::bad_magic:
        return "not a message of the protocol (bad magic)";
      case Errc::bad_version:
        return "a protocol version this client does not know";
      case Errc::bad_header_length:
        return "a header length other than the version's";
      case Errc::unknown_format:
        return "an unknown pixel format";
      case Errc::oversized:
        return "a length above the limit";
      case Errc::malformed:
        return "a malformed message";
      case Errc::server_error:
        return "the server refused and closed the connection";
      case Errc::bad_response:
        return "not the answer asked for";
    }
    return "unknown echoslice.client error";
  }
};
#pragma GCC diagnostic pop

}  // namespace

const boost::system::error_category& error_category() {
  static const Category category;
  return category;
}

boost::system::error_code make_error_code(Errc code) {
  return {static_cast<int>(code), error_category()};
}

bool connection_ended(const boost::system::error_code& code) {
  namespace error = boost::asio::error;
  return code == Errc::truncated || code == error::eof || code == error::connection_reset ||
         code == error::connection_aborted || code == error::broken_pipe;
}

}  // namespace echoslice::client
