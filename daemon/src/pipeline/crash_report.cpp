#include "echoslice/daemon/pipeline/crash_report.hpp"

#include <execinfo.h>
#include <signal.h>
#include <string.h>
#include <unistd.h>

#include <iterator>

namespace echoslice::daemon {

namespace {

// Only async-signal-safe calls: write(2), backtrace_symbols_fd (backtrace itself is made
// safe by calling it once before, which loads libgcc), sigaction, raise.
void write_text(const char* text) {
  const ssize_t ignored = ::write(STDERR_FILENO, text, ::strlen(text));
  (void)ignored;
}

[[maybe_unused]] void on_fatal_signal(int number) {
  write_text("echosliced: fatal signal ");
  const char* name = ::sigabbrev_np(number);
  write_text(name ? name : "?");
  write_text(", backtrace:\n");
  void* frames[64];
  const int depth = ::backtrace(frames, static_cast<int>(std::size(frames)));
  ::backtrace_symbols_fd(frames, depth, STDERR_FILENO);
  struct sigaction default_action {};
  default_action.sa_handler = SIG_DFL;
  ::sigemptyset(&default_action.sa_mask);
  ::sigaction(number, &default_action, nullptr);
  ::raise(number);
}

}  // namespace

void report_fatal_signals() {
  ::signal(SIGPIPE, SIG_IGN);
#if !defined(__SANITIZE_ADDRESS__) && !defined(__SANITIZE_THREAD__)  // theirs report better
  void* warm_up[1];
  ::backtrace(warm_up, 1);
  struct sigaction action {};
  action.sa_handler = on_fatal_signal;
  ::sigemptyset(&action.sa_mask);
  action.sa_flags = SA_RESETHAND;
  for (const int number : {SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGABRT}) {
    ::sigaction(number, &action, nullptr);
  }
#endif
}

}  // namespace echoslice::daemon
