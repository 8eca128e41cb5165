#pragma once
// The HTTP port a daemon started with http.listen = 127.0.0.1:0 bound, read from its status
// file (output.status_file = DIR/status.json), up to 30 s (2 cores, llvmpipe).

#include <chrono>
#include <cstdint>
#include <fstream>
#include <regex>
#include <thread>

#include <nlohmann/json.hpp>

#include "fixtures/temp_dir.hpp"
#include "process/child_process.hpp"

namespace echoslice::testing {

inline std::uint16_t http_port(const TempDir& dir, ChildProcess& daemon) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (std::chrono::steady_clock::now() < deadline && daemon.running()) {
    std::ifstream in(dir / "status.json");
    if (in) {
      try {
        const nlohmann::json status = nlohmann::json::parse(in);
        std::smatch match;
        const std::string url = status.at("http").at("url");
        if (std::regex_match(url, match, std::regex(R"(http://127\.0\.0\.1:(\d+)/)"))) {
          return static_cast<std::uint16_t>(std::stoi(match[1]));
        }
      } catch (const std::exception&) {
        // not written whole yet, or no HTTP side yet
      }
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return 0;
}

}  // namespace echoslice::testing
