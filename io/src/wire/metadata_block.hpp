#pragma once
// The scan frame's metadata block (docs/protocol.md, "Metadata block"): a version, then
// entries of tag, length and value, so that what later versions carry extends the block
// instead of the fixed body. Unknown tags are stepped over by their length.

#include <cstdint>
#include <span>
#include <vector>

#include "echoslice/io/core/result.hpp"
#include "echoslice/io/core/scan_metadata.hpp"

namespace echoslice::io::detail {

// Appends the block: modality always, the dB scale when there is one.
void append_metadata_block(std::vector<std::uint8_t>& body, const ScanMetadata& metadata);

// Reads a block that fills `bytes` exactly. The error says what is malformed, with the byte
// offset inside the block.
Result<ScanMetadata> read_metadata_block(std::span<const std::uint8_t> bytes);

}  // namespace echoslice::io::detail
