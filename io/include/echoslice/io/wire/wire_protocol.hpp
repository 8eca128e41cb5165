#pragma once
// The scan wire protocol (docs/protocol.md): versioned, little-endian, length-prefixed frames
// with a CRC-32 of the body, one scan a frame. `encode_scan` writes a frame; `FrameDecoder`
// takes a byte stream in pieces of any size (a TCP connection, datagrams reassembled) and
// gives back scans and, for everything else, a rejection with its reason — resynchronising
// on the next frame so that valid scans around bad bytes are kept.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <variant>
#include <vector>

#include "echoslice/io/core/scan.hpp"
#include "echoslice/io/core/scan_validator.hpp"

namespace echoslice::io {

inline constexpr std::uint8_t kFrameMagic[4] = {'E', 'S', 'L', 'C'};
// The encoder writes version 2 (the version-1 body, then the metadata block); the decoder reads
// both, a version-1 frame's scan with unknown metadata.
inline constexpr std::uint16_t kProtocolVersion = 2;
inline constexpr std::uint16_t kProtocolVersionWithoutMetadata = 1;
inline constexpr std::size_t kFrameHeaderBytes = 16;
inline constexpr std::uint16_t kScanFrameKind = 1;

// The scan body's codes, as docs/protocol.md's table defines them (not PixelFormat's values).
inline constexpr std::uint8_t kWireU8 = 0;
inline constexpr std::uint8_t kWireU16 = 1;
inline constexpr std::uint8_t kWireF32 = 2;
inline constexpr std::uint8_t kWireCartesian = 0;
inline constexpr std::uint8_t kWireFan = 1;
std::uint8_t wire_pixel_format(PixelFormat format);
std::optional<PixelFormat> pixel_format_from_wire(
    std::uint8_t code);  // none: not a documented code

// The metadata block's version, tags and codes (docs/protocol.md, "Metadata block"). A later
// block version only adds tags; the entry layout stays.
// 2: tag 3 (the bottom) added; a block of any version from 1 is read alike.
inline constexpr std::uint16_t kMetadataBlockVersion = 2;
inline constexpr std::uint16_t kMetadataTagModality = 1;
inline constexpr std::uint16_t kMetadataTagDbScale = 2;
inline constexpr std::uint32_t kMetadataModalityBytes = 1;
inline constexpr std::uint32_t kMetadataDbScaleBytes = 24;  // u8, 7 reserved, f64, f64
inline constexpr std::uint16_t kMetadataTagBottomRange = 3;  // f32 per column, NaN: none
inline constexpr std::uint8_t kWireModalityUnknown = 0;
inline constexpr std::uint8_t kWireModalitySonar = 1;
inline constexpr std::uint8_t kWireModalityUltrasound = 2;
inline constexpr std::uint8_t kWireModalityOther = 3;
inline constexpr std::uint8_t kWireDbAmplitude = 0;
inline constexpr std::uint8_t kWireDbSv = 1;
inline constexpr std::uint8_t kWireDbTs = 2;
std::uint8_t wire_modality(Modality modality);
std::optional<Modality> modality_from_wire(std::uint8_t code);  // none: not a documented code
std::uint8_t wire_db_quantity(DbQuantity quantity);
std::optional<DbQuantity> db_quantity_from_wire(std::uint8_t code);

// Encodes a scan (validated or not: the receiver validates) as one version-2 frame, its
// metadata in the block.
std::vector<std::uint8_t> encode_scan(const Scan& scan);

enum class FrameRejection {
  Garbage,      // bytes that are not a frame: skipped up to the next magic, one run once
  BadVersion,   // a protocol version this decoder does not read: the frame is skipped
  UnknownKind,  // a frame kind this decoder does not read: skipped
  Oversized,    // a length beyond the limit: not trusted, the stream resynchronises
  BadChecksum,  // the body's CRC-32 differs: the frame is skipped
  Malformed,    // the body does not parse (fields cut short, payload size ≠ dimensions)
  InvalidScan,  // the scan parses but fails validation (validate_scan's problem)
  Truncated,    // the stream ended inside a frame
  // Reasons of the transports and formats around the frames:
  FragmentLost,  // UDP: a fragment of the scan never arrived (or came too late); the scan is
                 // dropped
  Unreadable,    // a message or file of another format (OpenIGTLink, a watched file) that fails to
                 // read
};
const char* to_string(FrameRejection reason);
inline constexpr std::size_t kFrameRejectionCount = 10;

struct Rejected {
  FrameRejection reason;
  std::string message;              // what and where: "stream byte 1234: checksum 0x… ≠ 0x…"
  std::uint64_t stream_offset = 0;  // where the rejected bytes begin
  std::uint64_t bytes = 0;          // how many were passed over
};

struct DecodedScan {
  Scan scan;
  std::uint64_t stream_offset = 0;
  std::uint64_t bytes = 0;
};

using DecodeEvent = std::variant<DecodedScan, Rejected>;

struct DecoderLimits {
  std::uint32_t max_body_bytes = 256u << 20;  // ingest.max_frame_bytes
  ValidationLimits scan;
};

class FrameDecoder {
 public:
  explicit FrameDecoder(DecoderLimits limits = {});

  // Appends bytes; they are decoded by next().
  void feed(std::span<const std::uint8_t> bytes);
  // The next scan or rejection the buffered bytes make up, none while a frame is incomplete.
  std::optional<DecodeEvent> next();
  // At the end of the stream: rejections for garbage not reported yet and for a frame left
  // incomplete.
  std::vector<Rejected> finish();

  std::uint64_t bytes_fed() const { return consumed_ + buffer_.size(); }

 private:
  std::optional<DecodeEvent> decode_frame(std::size_t body_bytes, std::uint16_t version);
  void drop(std::size_t count);

  DecoderLimits limits_;
  std::optional<Rejected> take_garbage();

  std::vector<std::uint8_t> buffer_;
  std::uint64_t consumed_ = 0;  // stream offset of buffer_[0]
  // A run of garbage is reported once, when it ends (a frame starts, or the stream ends),
  // however the bytes arrived.
  std::uint64_t garbage_offset_ = 0;
  std::uint64_t garbage_bytes_ = 0;
};

}  // namespace echoslice::io
