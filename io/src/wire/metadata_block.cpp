#include "metadata_block.hpp"

#include <fmt/format.h>

#include "echoslice/io/core/little_endian.hpp"
#include "echoslice/io/wire/wire_protocol.hpp"

namespace echoslice::io {

std::uint8_t wire_modality(Modality modality) {
  switch (modality) {
    case Modality::Unknown:
      return kWireModalityUnknown;
    case Modality::Sonar:
      return kWireModalitySonar;
    case Modality::Ultrasound:
      return kWireModalityUltrasound;
    case Modality::Other:
      return kWireModalityOther;
  }
  return kWireModalityUnknown;
}

std::optional<Modality> modality_from_wire(std::uint8_t code) {
  switch (code) {
    case kWireModalityUnknown:
      return Modality::Unknown;
    case kWireModalitySonar:
      return Modality::Sonar;
    case kWireModalityUltrasound:
      return Modality::Ultrasound;
    case kWireModalityOther:
      return Modality::Other;
    default:
      return std::nullopt;
  }
}

std::uint8_t wire_db_quantity(DbQuantity quantity) {
  switch (quantity) {
    case DbQuantity::Amplitude:
      return kWireDbAmplitude;
    case DbQuantity::Sv:
      return kWireDbSv;
    case DbQuantity::Ts:
      return kWireDbTs;
  }
  return kWireDbAmplitude;
}

std::optional<DbQuantity> db_quantity_from_wire(std::uint8_t code) {
  switch (code) {
    case kWireDbAmplitude:
      return DbQuantity::Amplitude;
    case kWireDbSv:
      return DbQuantity::Sv;
    case kWireDbTs:
      return DbQuantity::Ts;
    default:
      return std::nullopt;
  }
}

namespace detail {

void append_metadata_block(std::vector<std::uint8_t>& body, const MetadataBlock& block) {
  const ScanMetadata& metadata = block.metadata;
  const bool with_bottom = !block.bottom_range_m.empty();
  append_little<std::uint16_t>(body, kMetadataBlockVersion);
  append_little<std::uint16_t>(
      body, static_cast<std::uint16_t>(1 + (metadata.db ? 1 : 0) + (with_bottom ? 1 : 0)));
  append_little<std::uint16_t>(body, kMetadataTagModality);
  append_little<std::uint32_t>(body, kMetadataModalityBytes);
  append_little<std::uint8_t>(body, wire_modality(metadata.modality));
  if (metadata.db) {
    append_little<std::uint16_t>(body, kMetadataTagDbScale);
    append_little<std::uint32_t>(body, kMetadataDbScaleBytes);
    append_little<std::uint8_t>(body, wire_db_quantity(metadata.db->quantity));
    for (int i = 0; i < 7; ++i) append_little<std::uint8_t>(body, 0);
    append_little<double>(body, metadata.db->at_zero_db);
    append_little<double>(body, metadata.db->at_one_db);
  }
  if (with_bottom) {
    append_little<std::uint16_t>(body, kMetadataTagBottomRange);
    append_little<std::uint32_t>(body, static_cast<std::uint32_t>(4 * block.bottom_range_m.size()));
    for (const float range : block.bottom_range_m) append_little<float>(body, range);
  }
}

Result<MetadataBlock> read_metadata_block(std::span<const std::uint8_t> bytes) {
  LittleEndianReader in(bytes);
  std::uint16_t version = 0, count = 0;
  if (!in.read(version) || !in.read(count)) {
    return Error{
        fmt::format("metadata block cut short: {} bytes, its header needs 4", bytes.size())};
  }
  if (version == 0) {
    return Error{"metadata block version 0 (versions start at 1)"};
  }
  MetadataBlock block;
  ScanMetadata& metadata = block.metadata;
  bool seen_modality = false, seen_db = false, seen_bottom = false;
  for (std::uint16_t i = 0; i < count; ++i) {
    const std::size_t at = in.offset();
    std::uint16_t tag = 0;
    std::uint32_t length = 0;
    if (!in.read(tag) || !in.read(length)) {
      return Error{fmt::format("metadata entry {} of {} at block byte {}: cut short in its header",
                               i, count, at)};
    }
    if (length > in.remaining()) {
      return Error{fmt::format(
          "metadata entry {} of {} (tag {}) at block byte {}: length {} runs past the body's "
          "end ({} bytes follow)",
          i, count, tag, at, length, in.remaining())};
    }
    const std::span<const std::uint8_t> value = bytes.subspan(in.offset(), length);
    (void)in.skip(length);
    const auto wrong_length = [&](std::uint32_t expected) {
      return Error{
          fmt::format("metadata entry {} (tag {}) at block byte {}: length {} (must be {})", i, tag,
                      at, length, expected)};
    };
    const auto repeated = [&] {
      return Error{
          fmt::format("metadata entry {} at block byte {}: tag {} given twice", i, at, tag)};
    };
    if (tag == kMetadataTagModality) {
      if (seen_modality) return repeated();
      if (length != kMetadataModalityBytes) return wrong_length(kMetadataModalityBytes);
      const std::optional<Modality> modality = modality_from_wire(value[0]);
      if (!modality) {
        return Error{fmt::format(
            "metadata entry {} at block byte {}: modality {} (0 unknown, 1 sonar, 2 ultrasound, "
            "3 other)",
            i, at, value[0])};
      }
      metadata.modality = *modality;
      seen_modality = true;
    } else if (tag == kMetadataTagDbScale) {
      if (seen_db) return repeated();
      if (length != kMetadataDbScaleBytes) return wrong_length(kMetadataDbScaleBytes);
      const std::optional<DbQuantity> quantity = db_quantity_from_wire(value[0]);
      if (!quantity) {
        return Error{fmt::format(
            "metadata entry {} at block byte {}: dB quantity {} (0 amplitude, 1 Sv, 2 TS)", i, at,
            value[0])};
      }
      for (std::size_t b = 1; b < 8; ++b) {
        if (value[b] != 0) {
          return Error{fmt::format(
              "metadata entry {} at block byte {}: reserved byte {} of the dB scale is {:#04x} "
              "(must be 0)",
              i, at, b, value[b])};
        }
      }
      metadata.db = DbScale{*quantity, load_little<double>(value.data() + 8),
                            load_little<double>(value.data() + 16)};
      seen_db = true;
    } else if (tag == kMetadataTagBottomRange) {
      // One f32 per column; the count against the width is validate_scan's (the block does
      // not know the width).
      if (seen_bottom) return repeated();
      if (length == 0 || length % 4 != 0) {
        return Error{fmt::format(
            "metadata entry {} (tag {}) at block byte {}: length {} (must be 4 bytes a column, "
            "at least one)",
            i, tag, at, length)};
      }
      block.bottom_range_m.resize(length / 4);
      for (std::size_t c = 0; c < block.bottom_range_m.size(); ++c) {
        block.bottom_range_m[c] = load_little<float>(value.data() + 4 * c);
      }
      seen_bottom = true;
    }
    // Any other tag is a later version's: stepped over by its length.
  }
  if (in.remaining() != 0) {
    return Error{
        fmt::format("{} bytes after the metadata block's {} entries", in.remaining(), count)};
  }
  return block;
}

}  // namespace detail
}  // namespace echoslice::io
