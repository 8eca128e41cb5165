#include "echoslice/daemon/send_command.hpp"

#include <chrono>
#include <cmath>
#include <thread>
#include <utility>  // boost 1.74 asio needs std::exchange before it

#include <fmt/format.h>
#include <boost/asio.hpp>

#include "echoslice/io/wire_protocol.hpp"

namespace echoslice::daemon {

namespace asio = boost::asio;
using asio::ip::tcp;

int run_send_command(const SendCommandOptions& options) {
  auto recording = io::open_recording(options.input, options.recording);
  if (!recording) {
    fmt::print(stderr, "echoslice send: {}\n", recording.error().message);
    return 2;
  }
  asio::io_context context;
  tcp::socket socket(context);
  boost::system::error_code ec;
  tcp::resolver resolver(context);
  const auto endpoints = resolver.resolve(options.host, std::to_string(options.port), ec);
  if (!ec) asio::connect(socket, endpoints, ec);
  if (ec) {
    fmt::print(stderr, "echoslice send: cannot connect to {}:{}: {}\n", options.host, options.port,
               ec.message());
    return 2;
  }
  std::uint64_t sent = 0, bytes = 0;
  bool broken = false;
  std::optional<double> first_time;
  auto start = std::chrono::steady_clock::now();
  io::SurveyReadReport report;
  do {
    first_time.reset();
    start = std::chrono::steady_clock::now();
    report = recording->read([&](io::Scan&& scan) {
      if (broken) return;
      // Recorded pace × speed: scan k leaves (t_k − t_0) / speed after the first.
      if (!first_time) first_time = scan.timestamp_s;
      if (options.speed > 0.0) {
        const double due = (scan.timestamp_s - *first_time) / options.speed;
        std::this_thread::sleep_until(start + std::chrono::duration<double>(due));
      }
      const std::vector<std::uint8_t> frame = io::encode_scan(scan);
      asio::write(socket, asio::buffer(frame), ec);
      if (ec) {
        fmt::print(stderr, "echoslice send: the connection broke after {} scans: {}\n", sent,
                   ec.message());
        broken = true;
        return;
      }
      ++sent;
      bytes += frame.size();
    });
  } while (options.loop && !broken);
  for (const std::string& problem : report.problems) {
    fmt::print(stderr, "echoslice send: skipped: {}\n", problem);
  }
  if (broken) return 2;
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  socket.shutdown(tcp::socket::shutdown_send, ec);
  fmt::print("sent {} scans ({:.1f} MB) to {}:{} in {:.2f} s{}\n", sent,
             static_cast<double>(bytes) / 1e6, options.host, options.port, seconds,
             report.skipped ? fmt::format(", {} skipped as invalid", report.skipped) : "");
  return report.skipped ? 1 : 0;
}

}  // namespace echoslice::daemon
