#include "echoslice/io/assert.hpp"

#include <cstdio>
#include <cstdlib>

namespace echoslice::io {

void assertion_failed(const char* expression, const char* message, std::source_location where) {
  std::fprintf(stderr, "%s:%u: %s: assertion '%s' failed: %s\n", where.file_name(),
               static_cast<unsigned>(where.line()), where.function_name(), expression, message);
  std::fflush(stderr);
  std::abort();
}

}  // namespace echoslice::io
