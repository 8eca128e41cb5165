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

// What the block carries of a scan: its stream's metadata, and what was measured on it.
struct MetadataBlock {
  ScanMetadata metadata;
  std::vector<float> bottom_range_m;  // Scan::bottom_range_m
};

// Appends the block: modality always, the dB scale and the bottom when there are.
void append_metadata_block(std::vector<std::uint8_t>& body, const MetadataBlock& block);

// Reads a block that fills `bytes` exactly. The error says what is malformed, with the byte
// offset inside the block.
Result<MetadataBlock> read_metadata_block(std::span<const std::uint8_t> bytes);

}  // namespace echoslice::io::detail
