#pragma once
// The datagram layer of KMALL recordings (EMdgmFormat.h Rev I): the common header, bounds-checked
// little-endian fields, and the contents of #MWC water column and #IIP installation text.

#include <cstddef>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "echoslice/io/core/little_endian.hpp"
#include "echoslice/io/core/result.hpp"
#include "echoslice/io/recordings/kmall_reader.hpp"

namespace echoslice::io::detail {

constexpr std::uint32_t kHeaderBytes = 20;

// Newest datagram versions whose layout this reader knows (EMdgmFormat.h Rev I). Newer ones
// keep the old fields in place and grow by their size fields, but the format promises nothing,
// so they are skipped and counted rather than guessed at.
std::optional<int> known_version(const std::string& type);

// Little-endian fields of one datagram, bounds-checked.
class KmallDatagram {
 public:
  explicit KmallDatagram(std::vector<std::uint8_t> data) : data_(std::move(data)) {}
  std::size_t size() const { return data_.size(); }
  bool has(std::size_t offset, std::size_t count) const {
    return offset <= data_.size() && count <= data_.size() - offset;
  }
  std::uint8_t u8(std::size_t o) const { return data_[o]; }
  std::int8_t i8(std::size_t o) const { return static_cast<std::int8_t>(data_[o]); }
  std::uint16_t u16(std::size_t o) const { return load_little<std::uint16_t>(data_.data() + o); }
  std::uint32_t u32(std::size_t o) const { return load_little<std::uint32_t>(data_.data() + o); }
  float f32(std::size_t o) const { return load_little<float>(data_.data() + o); }
  double f64(std::size_t o) const { return load_little<double>(data_.data() + o); }
  const std::uint8_t* data() const { return data_.data(); }

 private:
  std::vector<std::uint8_t> data_;
};

inline double header_time_s(const KmallDatagram& b) { return b.u32(12) + b.u32(16) * 1e-9; }

// The parsed #MWC; amplitudes (int8, 0.5 dB) only when asked for.
struct MwcContents {
  KmallPing ping;
  std::vector<std::vector<std::int8_t>> amplitudes;
};

Result<MwcContents> parse_mwc(const KmallDatagram& b, bool with_amplitudes,
                              const std::string& where);

// "A:k=v;k=v,B:k=v" → the key-value pairs of entry `name`.
std::map<std::string, std::string> iip_entry(const std::string& text, const std::string& name);

}  // namespace echoslice::io::detail
