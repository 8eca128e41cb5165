#pragma once
// echosliced run by a test as a user runs it: the arguments every such test starts it with
// (small frames, a quick status file, any free HTTP port) and the status file read back.
// ECHOSLICED_PATH is the test target's compile definition.

#include <chrono>
#include <cstdint>
#include <fstream>
#include <optional>
#include <regex>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "fixtures/temp_dir.hpp"
#include "process/child_process.hpp"

namespace echoslice::testing {

// Small frames and a quick status: the tests are about the pipeline, not the picture.
inline std::vector<std::string> daemon_args(const TempDir& dir, std::vector<std::string> more) {
  // clang-format off
  std::vector<std::string> args = {ECHOSLICED_PATH,
                                   "--set", "render.width=96",
                                   "--set", "render.height=64",
                                   "--set", "render.planes=32",
                                   "--set", "daemon.status_interval_s=0.1",
                                   "--set", "output.frame_file_interval_s=0",
                                   "--set", "output.frame_file=" + (dir / "frame.png").string(),
                                   "--set", "output.status_file=" + (dir / "status.json").string(),
                                   // Any free port: tests run side by side.
                                   "--set", "http.listen=127.0.0.1:0"};
  // clang-format on
  args.insert(args.end(), more.begin(), more.end());
  return args;
}

inline std::optional<nlohmann::json> read_status(const TempDir& dir) {
  std::ifstream in(dir / "status.json");
  if (!in) return std::nullopt;
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::parse_error&) {
    return std::nullopt;  // cannot happen with the atomic rename; fail the wait, not the parse
  }
}

// The newest status once `condition` holds for it (up to 30 s: 2 cores, sanitizers).
template <class F>
std::optional<nlohmann::json> status_when(const TempDir& dir, ChildProcess& daemon, F&& condition) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (std::chrono::steady_clock::now() < deadline && daemon.running()) {
    if (auto status = read_status(dir); status && condition(*status)) return status;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return std::nullopt;
}

// The port a `tcp listen 127.0.0.1:0` source was given.
inline std::uint16_t listening_port(const nlohmann::json& status) {
  const std::string description = status["sources"][0]["source"];
  std::smatch match;
  EXPECT_TRUE(std::regex_search(description, match, std::regex(R"(127\.0\.0\.1:(\d+))")))
      << description;
  return static_cast<std::uint16_t>(std::stoi(match[1]));
}

}  // namespace echoslice::testing
