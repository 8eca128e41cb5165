// The wire protocol's decoder (docs/protocol.md) on arbitrary bytes, fed in pieces whose
// sizes come from the input itself, as a TCP stream splits them. Every event must be a scan
// or a rejection; a crash, a leak or a hang is a finding.

#include <cstddef>
#include <cstdint>
#include <span>

#include "echoslice/io/wire/wire_protocol.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace echoslice::io;
  DecoderLimits limits;
  limits.max_body_bytes = 1u << 20;  // keeps a claimed huge length from being waited for
  FrameDecoder decoder(limits);
  // The first byte chooses the piece size (1–256): the same bytes, other arrival patterns.
  const std::size_t piece = size > 0 ? std::size_t{data[0]} + 1 : 1;
  for (std::size_t at = 0; at < size; at += piece) {
    decoder.feed(std::span<const std::uint8_t>(data + at, std::min(piece, size - at)));
    while (decoder.next()) {
    }
  }
  decoder.finish();
  return 0;
}
