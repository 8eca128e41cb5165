#include "commands/send_command.hpp"

#include <charconv>
#include <chrono>
#include <cmath>
#include <functional>
#include <memory>
#include <optional>
#include <string_view>
#include <thread>
#include <utility>  // boost 1.74 asio needs std::exchange before it

#include <fmt/format.h>
#include <CLI/CLI.hpp>
#include <boost/asio.hpp>

#include "command.hpp"
#include "echoslice/io/wire/udp_scan_sender.hpp"
#include "echoslice/io/wire/wire_protocol.hpp"
#include "shared_flags.hpp"

namespace echoslice::cli {

namespace asio = boost::asio;
using asio::ip::tcp;

io::Status parse_send_destination(const std::string& to, SendCommandOptions& options) {
  const io::Error expected{
      fmt::format("--to {}: expected HOST:PORT, tcp://HOST:PORT or udp://HOST:PORT", to)};
  std::string_view rest = to;
  SendTransport transport = SendTransport::Tcp;
  if (rest.starts_with("udp://")) {
    transport = SendTransport::Udp;
    rest.remove_prefix(6);
  } else if (rest.starts_with("tcp://")) {
    rest.remove_prefix(6);
  } else if (rest.find("://") != std::string_view::npos) {
    return expected;
  }
  const auto colon = rest.rfind(':');
  if (colon == std::string_view::npos || colon == 0) return expected;
  std::string_view host = rest.substr(0, colon);
  if (host.size() > 2 && host.front() == '[' && host.back() == ']') {
    host = host.substr(1, host.size() - 2);  // [::1]:5600
  }
  const std::string_view port_text = rest.substr(colon + 1);
  unsigned long port = 0;
  const auto [end, ec] =
      std::from_chars(port_text.data(), port_text.data() + port_text.size(), port);
  if (port_text.empty() || ec != std::errc() || end != port_text.data() + port_text.size()) {
    return expected;
  }
  if (port == 0 || port > 65535) {
    return io::Error{fmt::format("--to {}: port must be 1–65535", to)};
  }
  options.transport = transport;
  options.host = std::string(host);
  options.port = static_cast<std::uint16_t>(port);
  return io::Success{};
}

int run_send_command(const SendCommandOptions& options) {
  auto recording = io::open_recording(options.input, options.recording);
  if (!recording) {
    fmt::print(stderr, "echoslice send: {}\n", recording.error().message);
    return 2;
  }
  // One way out for frames, TCP or UDP: nothing, or what went wrong.
  std::function<std::optional<std::string>(const std::vector<std::uint8_t>&)> send_frame;
  std::string destination;
  asio::io_context context;
  tcp::socket socket(context);
  std::unique_ptr<io::UdpScanSender> udp;
  boost::system::error_code ec;
  if (options.transport == SendTransport::Udp) {
    try {
      udp = std::make_unique<io::UdpScanSender>(
          options.host, options.port,
          io::UdpSenderOptions{.datagram_bytes = options.datagram_bytes});
    } catch (const std::exception& error) {
      fmt::print(stderr, "echoslice send: {}\n", error.what());
      return 2;
    }
    destination = udp->destination();
    send_frame = [&](const std::vector<std::uint8_t>& frame) -> std::optional<std::string> {
      io::Status sent = udp->send_frame(frame);
      if (!sent) return sent.error().message;
      return std::nullopt;
    };
  } else {
    tcp::resolver resolver(context);
    const auto endpoints = resolver.resolve(options.host, std::to_string(options.port), ec);
    if (!ec) asio::connect(socket, endpoints, ec);
    if (ec) {
      fmt::print(stderr, "echoslice send: cannot connect to {}:{}: {}\n", options.host,
                 options.port, ec.message());
      return 2;
    }
    destination = fmt::format("{}:{}", options.host, options.port);
    send_frame = [&](const std::vector<std::uint8_t>& frame) -> std::optional<std::string> {
      asio::write(socket, asio::buffer(frame), ec);
      if (ec) return fmt::format("the connection broke: {}", ec.message());
      return std::nullopt;
    };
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
      if (auto error = send_frame(frame)) {
        fmt::print(stderr, "echoslice send: {} (after {} scans)\n", *error, sent);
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
  if (!udp) socket.shutdown(tcp::socket::shutdown_send, ec);
  fmt::print("sent {} scans ({:.1f} MB{}) to {} in {:.2f} s{}\n", sent,
             static_cast<double>(bytes) / 1e6,
             udp ? fmt::format(" in {} datagrams", udp->datagrams_sent()) : "", destination,
             seconds, report.skipped ? fmt::format(", {} skipped as invalid", report.skipped) : "");
  return report.skipped ? 1 : 0;
}

void add_send_command(CLI::App& app, Commands& commands) {
  struct State {
    SendCommandOptions options;
    RecordingFlags recording;
    std::string to;
    const CLI::Option* datagram_bytes = nullptr;
  };
  auto state = std::make_shared<State>();
  SendCommandOptions& send = state->options;
  auto* command = app.add_subcommand(
      "send",
      "Stream a recording into a running daemon over TCP or UDP (docs/protocol.md), at the "
      "recorded pace times --speed.");
  command->add_option("INPUT", send.input, kInputHelp)->required();
  add_recording_flags(*command, state->recording);
  command
      ->add_option("--to", state->to,
                   "The daemon's source: HOST:PORT or tcp://HOST:PORT (TCP), udp://HOST:PORT")
      ->required();
  state->datagram_bytes =
      command
          ->add_option("--datagram-bytes", send.datagram_bytes,
                       "UDP: largest datagram, fragment header included (1400 on a LAN avoids "
                       "IP fragmentation)")
          ->check(CLI::Range(io::kFragmentHeaderBytes + 1, io::kMaxDatagramBytes))
          ->capture_default_str();
  command
      ->add_option("--speed", send.speed,
                   "Pace: recorded timing × this (2 = twice as fast); 0: as fast as possible")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  command->add_flag("--loop", send.loop, "Start again after the last scan (stop with Ctrl-C)");
  commands.push_back({command, [state] {
                        SendCommandOptions& options = state->options;
                        if (!apply_recording_flags(state->recording, options.recording, "send"))
                          return 2;
                        if (io::Status to = parse_send_destination(state->to, options); !to) {
                          fmt::print(stderr, "echoslice send: {}\n", to.error().message);
                          return 2;
                        }
                        if (state->datagram_bytes->count() > 0 &&
                            options.transport != SendTransport::Udp) {
                          fmt::print(stderr,
                                     "echoslice send: --datagram-bytes applies to udp:// only "
                                     "(--to {})\n",
                                     state->to);
                          return 2;
                        }
                        return run_send_command(options);
                      }});
}

}  // namespace echoslice::cli
