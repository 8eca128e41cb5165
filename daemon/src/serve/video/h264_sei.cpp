#include "echoslice/daemon/serve/video/h264_sei.hpp"

#include <cstddef>

namespace echoslice::daemon {

namespace {

// payloadType and payloadSize: 0xFF for each full 255, then the rest (7.3.2.3.1).
void put_sei_number(std::vector<std::uint8_t>& rbsp, std::size_t value) {
  for (; value >= 255; value -= 255) rbsp.push_back(0xFF);
  rbsp.push_back(static_cast<std::uint8_t>(value));
}

// Where the NAL unit after `from` starts (the byte after its 00 00 01), or the end.
std::size_t next_nal(std::span<const std::uint8_t> bytes, std::size_t from) {
  for (std::size_t i = from; i + 3 <= bytes.size(); ++i) {
    if (bytes[i] == 0 && bytes[i + 1] == 0 && bytes[i + 2] == 1) return i + 3;
  }
  return bytes.size();
}

}  // namespace

std::vector<std::uint8_t> sei_user_data_unregistered(const std::array<std::uint8_t, 16>& uuid,
                                                     std::span<const std::uint8_t> payload) {
  std::vector<std::uint8_t> rbsp;
  put_sei_number(rbsp, 5);  // user_data_unregistered
  put_sei_number(rbsp, uuid.size() + payload.size());
  rbsp.insert(rbsp.end(), uuid.begin(), uuid.end());
  rbsp.insert(rbsp.end(), payload.begin(), payload.end());
  rbsp.push_back(0x80);  // rbsp_stop_one_bit, then alignment zeros

  // Start code, then nal_unit_header: forbidden_zero_bit 0, nal_ref_idc 0, nal_unit_type 6.
  std::vector<std::uint8_t> nal{0x00, 0x00, 0x00, 0x01, 0x06};
  int zeros = 0;
  for (const std::uint8_t byte : rbsp) {
    // 00 00 followed by 00–03 would read as a start code or an escape (7.4.1.1).
    if (zeros >= 2 && byte <= 0x03) {
      nal.push_back(0x03);
      zeros = 0;
    }
    nal.push_back(byte);
    zeros = byte == 0 ? zeros + 1 : 0;
  }
  return nal;
}

std::vector<std::uint8_t> with_sei(std::span<const std::uint8_t> access_unit,
                                   std::span<const std::uint8_t> sei) {
  std::size_t insert_at = access_unit.size();
  for (std::size_t start = next_nal(access_unit, 0); start < access_unit.size();
       start = next_nal(access_unit, start)) {
    const int type = access_unit[start] & 0x1F;
    if (type >= 1 && type <= 5) {
      // Before the start code, counting a leading zero byte of a four-byte one.
      insert_at = start - 3;
      if (insert_at > 0 && access_unit[insert_at - 1] == 0) --insert_at;
      break;
    }
  }
  std::vector<std::uint8_t> out(access_unit.begin(),
                                access_unit.begin() + static_cast<std::ptrdiff_t>(insert_at));
  out.insert(out.end(), sei.begin(), sei.end());
  out.insert(out.end(), access_unit.begin() + static_cast<std::ptrdiff_t>(insert_at),
             access_unit.end());
  return out;
}

}  // namespace echoslice::daemon
