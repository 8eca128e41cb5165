#pragma once
// What every listening socket shares (the TCP scan source, HTTP, the frame stream): opening
// the listener, and the loop that accepts connections until the listener closes. After a
// failed accept the loop accepts again at once, or after the pause the failure asks for
// (accept_failures.hpp), waited on a timer on the acceptor's executor, so that accepts and the
// close stay in turn.

#include <utility>  // boost 1.74 asio needs std::exchange before it

#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/system/error_code.hpp>

#include "echoslice/io/net/accept_failures.hpp"

namespace echoslice::io {

// Opens, binds and listens (with SO_REUSEADDR, so that a restart finds its port): the error of
// the first step that failed, for the caller to name its key in.
inline boost::system::error_code listen_on(boost::asio::ip::tcp::acceptor& acceptor,
                                           const boost::asio::ip::tcp::endpoint& endpoint) {
  using boost::asio::ip::tcp;
  boost::system::error_code ec;
  acceptor.open(endpoint.protocol(), ec);
  if (!ec) acceptor.set_option(tcp::acceptor::reuse_address(true), ec);
  if (!ec) acceptor.bind(endpoint, ec);
  if (!ec) acceptor.listen(boost::asio::socket_base::max_listen_connections, ec);
  return ec;
}

// Waits out the pause a failed accept asks for, then calls `accept`; at once when none.
template <class Accept>
void accept_again_after(AcceptFailures& failures, boost::asio::steady_timer& timer,
                        const boost::system::error_code& ec, Accept accept) {
  const auto pause = failures.failed(ec.value(), ec.message(), AcceptFailures::Clock::now());
  if (pause == AcceptFailures::Clock::duration::zero()) return accept();
  timer.expires_after(pause);
  // Cancelled by a stop: no accept after it. An acceptor closed meanwhile fails the accept.
  timer.async_wait([accept = std::move(accept)](const boost::system::error_code& wait) mutable {
    if (!wait) accept();
  });
}

// The listener, its failure policy and the timer its pauses wait on; they outlive the loop.
struct Listener {
  boost::asio::ip::tcp::acceptor& acceptor;
  AcceptFailures& failures;
  boost::asio::steady_timer& pause;
};

// Accepts until the acceptor closes. Each connection's socket is made on `socket_executor()`
// (a strand of its own where the context runs on several threads) and handed to `accepted`;
// `failed(ec)` is told of each failed accept before the pause.
template <class SocketExecutor, class Accepted, class Failed>
void accept_connections(Listener listener, SocketExecutor socket_executor, Accepted accepted,
                        Failed failed) {
  listener.acceptor.async_accept(
      socket_executor(),
      [listener, socket_executor, accepted, failed](const boost::system::error_code& ec,
                                                    boost::asio::ip::tcp::socket socket) mutable {
        if (ec == boost::asio::error::operation_aborted || !listener.acceptor.is_open()) {
          return;  // stopping
        }
        const auto again = [=] { accept_connections(listener, socket_executor, accepted, failed); };
        if (ec) {
          // Out of descriptors the connection stays in the backlog: pause, do not spin, and
          // never stop accepting (a client must be heard once descriptors free up).
          failed(ec);
          return accept_again_after(listener.failures, listener.pause, ec, again);
        }
        listener.failures.accepted();
        accepted(std::move(socket));
        again();
      });
}

}  // namespace echoslice::io
