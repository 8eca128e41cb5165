#include "progress.hpp"

#include <cstdio>

#include <fmt/format.h>
#include <unistd.h>

namespace echoslice::cli {

Progress::Progress(std::string what, std::size_t total)
    : what_(std::move(what)),
      total_(total),
      terminal_(isatty(STDERR_FILENO) == 1),
      start_(std::chrono::steady_clock::now()),
      last_draw_(start_) {}

void Progress::update(std::size_t done) {
  const auto now = std::chrono::steady_clock::now();
  if (terminal_) {
    if (now - last_draw_ < std::chrono::milliseconds(100) && done != total_) return;
    last_draw_ = now;
    fmt::print(stderr, "\r{}: {}/{}", what_, done, total_);
    std::fflush(stderr);
    return;
  }
  // Only long jobs report in steps; a short one prints just its final line.
  if (now - start_ < std::chrono::seconds(2) || total_ == 0) return;
  const std::size_t decile = done * 10 / total_;
  if (decile > last_decile_) {
    last_decile_ = decile;
    fmt::print(stderr, "{}: {}/{} ({}%)\n", what_, done, total_, decile * 10);
  }
}

void Progress::finish() {
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  fmt::print(stderr, "{}{}: {} done in {:.1f} s\n", terminal_ ? "\r" : "", what_, total_, seconds);
}

}  // namespace echoslice::cli
