#pragma once
// `echoslice send INPUT --to [tcp://|udp://]HOST:PORT [--speed X]`: streams a recording into a
// running daemon in the wire protocol (docs/protocol.md) at the recorded pace × speed, over
// TCP, or over UDP cut into datagrams (docs/protocol.md, UDP).

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>

#include "echoslice/io/core/result.hpp"
#include "echoslice/io/recordings/recording.hpp"
#include "echoslice/io/wire/udp_fragments.hpp"

namespace echoslice::cli {

enum class SendTransport { Tcp, Udp };

struct SendCommandOptions {
  std::filesystem::path input;
  io::RecordingOptions recording;
  SendTransport transport = SendTransport::Tcp;
  std::string host = "127.0.0.1";
  std::uint16_t port = 0;
  double speed = 1.0;  // × recorded pace; 0: as fast as the connection takes them
  bool loop = false;   // start again after the last scan (stopped by a signal)
  std::size_t datagram_bytes = io::kDefaultDatagramBytes;  // UDP, fragment header included
};

// Reads `--to`: HOST:PORT or tcp://HOST:PORT (TCP), udp://HOST:PORT; an IPv6 host in brackets
// ([::1]:5600). Sets transport, host and port; the error quotes the text and what is accepted.
io::Status parse_send_destination(const std::string& to, SendCommandOptions& options);

// Exit status: 0 every scan sent, 1 some scans of the recording skipped as invalid, 2 the
// input unusable or the connection refused or broken (UDP: the datagrams refused).
int run_send_command(const SendCommandOptions& options);

}  // namespace echoslice::cli
