#pragma once
// A wire-protocol sender on its own thread, as an acquisition machine is: reference-sized
// scans (Paper D, Table 1: 434 × 343 u8, 149 kB) over one TCP connection at a set rate; and
// a process's resident memory, for the tests that bound it.

#include <atomic>
#include <chrono>
#include <cstdint>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include <sys/types.h>
#include <boost/asio.hpp>

#include "echoslice/io/wire/wire_protocol.hpp"
#include "reference/scan_factory.hpp"

namespace echoslice::testing {

constexpr std::uint32_t kScanWidth = 434;
constexpr std::uint32_t kScanHeight = 343;

inline io::Scan numbered_scan(std::uint64_t n) {
  io::Scan scan = make_scan(kScanWidth, kScanHeight);
  scan.sequence = n;
  scan.timestamp_s = 10.0 + 0.01 * static_cast<double>(n);
  scan.pose[3] = glm::dvec4(0.0, 0.002 * static_cast<double>(n), 0.0, 1.0);
  return scan;
}

// Sends `count` scans over one TCP connection, `rate_hz` a second (0: as fast as the daemon
// takes them), on its own thread. `sent` counts those written whole.
class ScanSender {
 public:
  ScanSender(std::uint16_t port, std::uint64_t count, double rate_hz)
      : thread_([this, port, count, rate_hz] { send(port, count, rate_hz); }) {}
  ~ScanSender() {
    stop_.store(true);
    thread_.join();
  }
  std::uint64_t sent() const { return sent_.load(); }
  bool finished() const { return finished_.load(); }

 private:
  void send(std::uint16_t port, std::uint64_t count, double rate_hz) {
    namespace asio = boost::asio;
    asio::io_context context;
    asio::ip::tcp::socket socket(context);
    boost::system::error_code ec;
    socket.connect({asio::ip::make_address("127.0.0.1"), port}, ec);
    const auto start = std::chrono::steady_clock::now();
    for (std::uint64_t n = 0; !ec && n < count && !stop_.load(); ++n) {
      if (rate_hz > 0.0) {
        std::this_thread::sleep_until(
            start + std::chrono::duration_cast<std::chrono::nanoseconds>(
                        std::chrono::duration<double>(static_cast<double>(n) / rate_hz)));
      }
      const std::vector<std::uint8_t> frame = io::encode_scan(numbered_scan(n));
      asio::write(socket, asio::buffer(frame), ec);
      if (!ec) sent_.fetch_add(1);
    }
    finished_.store(true);
  }

  std::atomic<bool> stop_{false};
  std::atomic<std::uint64_t> sent_{0};
  std::atomic<bool> finished_{false};
  std::thread thread_;
};

// Resident memory of a process in bytes, from /proc (0 once it is gone).
inline std::uint64_t resident_bytes(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("VmRSS:", 0) == 0) return std::stoull(line.substr(6)) * 1024;
  }
  return 0;
}

}  // namespace echoslice::testing
