#pragma once
// Assertions for programming errors. They stay on in release builds: a violated invariant
// in a long-running daemon must stop it loudly, not corrupt a survey quietly.
// (__FILE__/__LINE__ rather than std::source_location: clang 14, which builds the fuzzers,
// has no source_location with Debian 12's libstdc++.)

namespace echoslice::io {

[[noreturn]] void assertion_failed(const char* expression, const char* message, const char* file,
                                   unsigned line, const char* function);

}  // namespace echoslice::io

#define ECHOSLICE_ASSERT(condition, message)                                                \
  do {                                                                                      \
    if (!(condition)) [[unlikely]]                                                          \
      ::echoslice::io::assertion_failed(#condition, message, __FILE__, __LINE__, __func__); \
  } while (false)
