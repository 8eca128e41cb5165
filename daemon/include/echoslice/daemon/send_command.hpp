#pragma once
// `echoslice send INPUT --to HOST:PORT [--speed X]`: streams a recording into a running
// daemon over TCP in the wire protocol (docs/protocol.md), at the recorded pace × speed.

#include <cstdint>
#include <filesystem>
#include <string>

#include "echoslice/io/recording.hpp"

namespace echoslice::daemon {

struct SendCommandOptions {
  std::filesystem::path input;
  io::RecordingOptions recording;
  std::string host = "127.0.0.1";
  std::uint16_t port = 0;
  double speed = 1.0;  // × recorded pace; 0: as fast as the connection takes them
  bool loop = false;   // start again after the last scan (stopped by a signal)
};

// Exit status: 0 every scan sent, 1 some scans of the recording skipped as invalid, 2 the
// input unusable or the connection refused or broken.
int run_send_command(const SendCommandOptions& options);

}  // namespace echoslice::daemon
