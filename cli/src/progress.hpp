#pragma once
// Progress of long command-line work on stderr: a self-rewriting line on a terminal,
// a line every 10 % otherwise (logs stay readable).

#include <chrono>
#include <cstddef>
#include <string>

namespace echoslice::cli {

class Progress {
 public:
  Progress(std::string what, std::size_t total);
  void update(std::size_t done);
  void finish();

 private:
  std::string what_;
  std::size_t total_;
  bool terminal_;
  std::size_t last_decile_ = 0;
  std::chrono::steady_clock::time_point start_;
  std::chrono::steady_clock::time_point last_draw_;
};

}  // namespace echoslice::cli
