#include "echoslice/io/wire/udp_scan_sender.hpp"

#include <random>
#include <stdexcept>
#include <utility>  // boost 1.74 asio needs std::exchange before it

#include <fmt/format.h>
#include <boost/asio.hpp>

#include "echoslice/io/wire/wire_protocol.hpp"

namespace echoslice::io {

namespace asio = boost::asio;
using asio::ip::udp;

struct UdpScanSender::Impl {
  asio::io_context context;
  udp::socket socket{context};
  UdpSenderOptions options;
  std::string destination;
  std::uint32_t next_scan_id = 0;
  std::uint64_t datagrams = 0;
  std::uint64_t bytes = 0;
};

UdpScanSender::UdpScanSender(const std::string& host, std::uint16_t port, UdpSenderOptions options)
    : impl_(std::make_unique<Impl>()) {
  if (options.datagram_bytes <= kFragmentHeaderBytes ||
      options.datagram_bytes > kMaxDatagramBytes) {
    throw std::invalid_argument(fmt::format(
        "datagram size {} bytes: must be {}–{} (the {}-byte fragment header and at least one "
        "frame byte, within a UDP datagram)",
        options.datagram_bytes, kFragmentHeaderBytes + 1, kMaxDatagramBytes, kFragmentHeaderBytes));
  }
  impl_->options = options;
  const bool v6 = host.find(':') != std::string::npos;
  impl_->destination =
      v6 ? fmt::format("udp://[{}]:{}", host, port) : fmt::format("udp://{}:{}", host, port);
  boost::system::error_code ec;
  udp::resolver resolver(impl_->context);
  const auto endpoints = resolver.resolve(host, std::to_string(port), ec);
  if (!ec && endpoints.empty()) ec = asio::error::host_not_found;
  // Connected, so that the kernel reports a port nobody listens on (ICMP) to a later send.
  if (!ec) impl_->socket.open(endpoints.begin()->endpoint().protocol(), ec);
  if (!ec) impl_->socket.connect(endpoints.begin()->endpoint(), ec);
  if (ec) {
    throw std::runtime_error(
        fmt::format("cannot send to {}: {}", impl_->destination, ec.message()));
  }
  // A random first id: a sender restarted on the same source port does not reuse the ids the
  // receiver has just seen from it.
  impl_->next_scan_id = std::random_device{}();
}

UdpScanSender::~UdpScanSender() = default;

Status UdpScanSender::send(const Scan& scan) { return send_frame(encode_scan(scan)); }

Status UdpScanSender::send_frame(std::span<const std::uint8_t> frame) {
  const std::uint32_t scan_id = impl_->next_scan_id++;
  for (const auto& datagram : fragment_frame(frame, scan_id, impl_->options.datagram_bytes)) {
    boost::system::error_code ec;
    impl_->socket.send(asio::buffer(datagram), 0, ec);
    if (ec == asio::error::connection_refused) {
      return Error{
          fmt::format("{}: datagrams refused (nobody receives there)", impl_->destination)};
    }
    if (ec) return Error{fmt::format("{}: send failed: {}", impl_->destination, ec.message())};
    ++impl_->datagrams;
    impl_->bytes += datagram.size();
  }
  return Success{};
}

std::string UdpScanSender::destination() const { return impl_->destination; }
std::uint64_t UdpScanSender::datagrams_sent() const { return impl_->datagrams; }
std::uint64_t UdpScanSender::bytes_sent() const { return impl_->bytes; }

}  // namespace echoslice::io
