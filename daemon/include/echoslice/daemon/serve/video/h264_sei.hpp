#pragma once
// H.264 (ITU-T H.264, 7.3 and Annex D) SEI "user data unregistered" messages: each encoded
// frame carries its metadata record (video_metadata.hpp) in one, so that a recorder or a
// player keeps when and from where a frame was rendered with its picture.

#include <array>
#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

namespace echoslice::daemon {

// The UUID (uuid_iso_iec_11578) that marks echoslice's frame metadata; a reader skips user
// data with any other.
inline constexpr std::array<std::uint8_t, 16> kFrameMetadataUuid{
    0x8e, 0x3b, 0x5c, 0x41, 0x2f, 0x6a, 0x4d, 0x17, 0x9c, 0x52, 0xe0, 0x1d, 0x7a, 0x64, 0xb3, 0x09};

// One SEI NAL unit (nal_unit_type 6) holding one user_data_unregistered message (payloadType
// 5) of `uuid` and `payload`, with its start code (00 00 00 01), emulation prevention bytes
// and rbsp trailing bits.
std::vector<std::uint8_t> sei_user_data_unregistered(const std::array<std::uint8_t, 16>& uuid,
                                                     std::span<const std::uint8_t> payload);

// `access_unit` (Annex B byte stream, one picture) with `sei` inserted before its first VCL
// NAL unit (types 1–5), after any access unit delimiter, SPS and PPS (7.4.1.2.3); appended
// when the unit has none.
std::vector<std::uint8_t> with_sei(std::span<const std::uint8_t> access_unit,
                                   std::span<const std::uint8_t> sei);

}  // namespace echoslice::daemon
