// The PLUS sequence metafile reader (docs/formats.md) on arbitrary bytes: the header, then
// every frame's pose and pixels through validation. Errors are values; a crash is a finding.

#include <cstddef>
#include <cstdint>

#include "echoslice/io/recordings/plus_sequence.hpp"
#include "fuzz_input_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace echoslice;
  const auto file = fuzz::input_file(data, size, ".mha");
  auto reader = io::PlusSequenceReader::open(file);
  if (!reader) return 0;
  io::ValidationLimits limits;
  limits.max_width = 2048;  // a header claiming a huge image must not exhaust the fuzzer
  limits.max_height = 2048;
  (void)reader.value().read([](io::Scan&&) {}, {}, limits);
  return 0;
}
