#pragma once
// Assertions for programming errors. They stay on in release builds: a violated invariant
// in a long-running daemon must stop it loudly, not corrupt a survey quietly.

#include <source_location>

namespace echoslice::io {

[[noreturn]] void assertion_failed(const char* expression, const char* message,
                                   std::source_location where);

}  // namespace echoslice::io

#define ECHOSLICE_ASSERT(condition, message)                                                   \
  do {                                                                                         \
    if (!(condition)) [[unlikely]]                                                             \
      ::echoslice::io::assertion_failed(#condition, message, std::source_location::current()); \
  } while (false)
