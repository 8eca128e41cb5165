#pragma once
// The step every acceptor takes after a failed accept (accept_failures.hpp): accept again at
// once, or after the pause the failure asks for, waited on `timer` (on the acceptor's
// executor, so that accepts and the close stay in turn).

#include <utility>  // boost 1.74 asio needs std::exchange before it

#include <boost/asio/steady_timer.hpp>
#include <boost/system/error_code.hpp>

#include "echoslice/io/net/accept_failures.hpp"

namespace echoslice::io {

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

}  // namespace echoslice::io
