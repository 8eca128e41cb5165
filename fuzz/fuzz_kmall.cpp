// The Kongsberg KMALL reader (docs/formats.md) on arbitrary bytes: the datagram index, then
// every ping's water column through validation.

#include <cstddef>
#include <cstdint>

#include "echoslice/io/recordings/kmall_reader.hpp"
#include "fuzz_input_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace echoslice;
  // Half the inputs as the .kmall (datagrams, navigation), half as the .kmwcd (the water
  // column) of a recording without its other half.
  const auto file = fuzz::input_file(data, size, size % 2 ? ".kmwcd" : ".kmall");
  auto reader = io::KmallReader::open(file);
  if (!reader) return 0;
  io::ValidationLimits limits;
  limits.max_width = 2048;
  limits.max_height = 4096;
  (void)reader.value().read(
      {}, [](io::Scan&&) {}, {}, limits);
  return 0;
}
