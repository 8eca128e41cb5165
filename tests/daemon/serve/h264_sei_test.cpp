// The SEI messages the video carries, read back by a decoder written here from ITU-T H.264:
// the Annex B start code, the NAL unit header (7.3.1: forbidden_zero_bit, nal_ref_idc,
// nal_unit_type), emulation prevention removed (7.4.1.1: 00 00 03 → 00 00), sei_message
// (7.3.2.3.1: payloadType and payloadSize as runs of 0xFF plus a last byte),
// user_data_unregistered (D.1.7: a 16-byte UUID, then the payload), rbsp_trailing_bits.

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "echoslice/daemon/serve/video/h264_sei.hpp"

namespace echoslice::daemon {
namespace {

struct Message {
  int nal_ref_idc = -1;
  int payload_type = -1;
  std::array<std::uint8_t, 16> uuid{};
  std::vector<std::uint8_t> payload;
};

std::optional<Message> decode(const std::vector<std::uint8_t>& nal) {
  if (nal.size() < 5 || nal[0] != 0 || nal[1] != 0 || nal[2] != 0 || nal[3] != 1) return {};
  const std::uint8_t header = nal[4];
  if ((header & 0x80) != 0 || (header & 0x1F) != 6) return {};
  Message m;
  m.nal_ref_idc = (header >> 5) & 3;
  std::vector<std::uint8_t> rbsp;
  int zeros = 0;
  for (std::size_t i = 5; i < nal.size(); ++i) {
    if (zeros >= 2 && nal[i] <= 0x03) {
      // Inside a NAL unit, 00 00 is followed by 03 (then any byte) and never by 00–02.
      if (nal[i] != 0x03) return {};
      zeros = 0;
      continue;
    }
    rbsp.push_back(nal[i]);
    zeros = nal[i] == 0 ? zeros + 1 : 0;
  }
  std::size_t at = 0;
  auto number = [&]() -> std::optional<std::size_t> {
    std::size_t value = 0;
    while (at < rbsp.size() && rbsp[at] == 0xFF) value += rbsp[at++];
    if (at >= rbsp.size()) return std::nullopt;
    return value + rbsp[at++];
  };
  const auto type = number();
  const auto size = number();
  if (!type || !size || *size < 16 || at + *size + 1 != rbsp.size()) return {};
  m.payload_type = static_cast<int>(*type);
  std::copy(rbsp.begin() + at, rbsp.begin() + at + 16, m.uuid.begin());
  m.payload.assign(rbsp.begin() + at + 16, rbsp.begin() + at + *size);
  if (rbsp.back() != 0x80) return {};  // rbsp_stop_one_bit and the alignment zeros
  return m;
}

TEST(H264Sei, UserDataReadsBackWhateverItsBytesAndSize) {
  const std::array<std::uint8_t, 16> uuid = kFrameMetadataUuid;
  // Payloads that need escapes (runs of zeros before 00–03) and sizes around the 255 steps.
  for (const std::size_t size : {0u, 1u, 238u, 239u, 240u, 254u, 255u, 494u, 495u, 4000u}) {
    std::vector<std::uint8_t> payload(size);
    for (std::size_t i = 0; i < size; ++i) {
      payload[i] = static_cast<std::uint8_t>(i % 5 == 4 ? i % 4 : 0);  // 00 00 00 00 0k …
    }
    const std::vector<std::uint8_t> nal = sei_user_data_unregistered(uuid, payload);
    const auto m = decode(nal);
    ASSERT_TRUE(m) << "payload of " << size << " bytes";
    EXPECT_EQ(m->nal_ref_idc, 0);
    EXPECT_EQ(m->payload_type, 5);  // user_data_unregistered
    EXPECT_EQ(m->uuid, uuid);
    EXPECT_EQ(m->payload, payload) << size;
    // No start code inside the unit: 00 00 00/01/02 never appears after its own.
    for (std::size_t i = 4; i + 2 < nal.size(); ++i) {
      EXPECT_FALSE(nal[i] == 0 && nal[i + 1] == 0 && nal[i + 2] <= 2) << "at " << i;
    }
  }
}

TEST(H264Sei, TheMessageGoesBeforeThePicturesFirstSliceAfterItsParameterSets) {
  const std::vector<std::uint8_t> sei = {0, 0, 0, 1, 0x06, 0xAA};
  // AUD (9), SPS (7), PPS (8) with four-byte start codes, then an IDR slice (5) with a
  // three-byte one.
  const std::vector<std::uint8_t> unit = {0, 0, 0, 1, 0x09, 0xF0, 0, 0, 0, 1,    0x67, 1,   2,
                                          0, 0, 0, 1, 0x68, 3,    0, 0, 1, 0x65, 0x88, 0x84};
  const std::vector<std::uint8_t> expected = {0,    0, 0, 1, 0x09, 0xF0, 0,   0, 0, 1, 0x67, 1,
                                              2,    0, 0, 0, 1,    0x68, 3,   0, 0, 0, 1,    0x06,
                                              0xAA, 0, 0, 1, 0x65, 0x88, 0x84};
  EXPECT_EQ(with_sei(unit, sei), expected);
  // A non-IDR slice (1) behind a four-byte start code: before its leading zero byte.
  const std::vector<std::uint8_t> p = {0, 0, 0, 1, 0x09, 0x30, 0, 0, 0, 1, 0x41, 0x9A};
  const std::vector<std::uint8_t> p_expected = {0, 0,    0,    1, 0x09, 0x30, 0, 0,    0,
                                                1, 0x06, 0xAA, 0, 0,    0,    1, 0x41, 0x9A};
  EXPECT_EQ(with_sei(p, sei), p_expected);
  // No slice at all: at the end.
  const std::vector<std::uint8_t> none = {0, 0, 0, 1, 0x09, 0x10};
  std::vector<std::uint8_t> none_expected = none;
  none_expected.insert(none_expected.end(), sei.begin(), sei.end());
  EXPECT_EQ(with_sei(none, sei), none_expected);
}

}  // namespace
}  // namespace echoslice::daemon
