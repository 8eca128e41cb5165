#include "echoslice/io/core/assert.hpp"

#include <cstdio>
#include <cstdlib>

namespace echoslice::io {

void assertion_failed(const char* expression, const char* message, const char* file, unsigned line,
                      const char* function) {
  std::fprintf(stderr, "%s:%u: %s: assertion '%s' failed: %s\n", file, line, function, expression,
               message);
  std::fflush(stderr);
  std::abort();
}

}  // namespace echoslice::io
