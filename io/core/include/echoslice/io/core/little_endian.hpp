#pragma once
// Little-endian fields in byte buffers, whatever the host's byte order: the one way the wire
// protocols, the frame stream and the recording readers load and store them.

#include <bit>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <type_traits>
#include <vector>

#include <boost/endian/conversion.hpp>

namespace echoslice::io {

// What a field may be: an integer (not bool), float or double.
template <class T>
concept LittleEndianField = (std::is_integral_v<T> && !std::is_same_v<T, bool>) ||
                            std::is_same_v<T, float> || std::is_same_v<T, double>;

namespace little_endian_detail {

// Boost.Endian converts integers only: a float travels as the unsigned integer of its size.
template <class T>
using Bits = std::conditional_t<std::is_integral_v<T>, T,
                                std::conditional_t<sizeof(T) == 4, std::uint32_t, std::uint64_t>>;

}  // namespace little_endian_detail

// The field of type T in the sizeof(T) bytes at p.
template <LittleEndianField T>
T load_little(const std::uint8_t* p) {
  using Bits = little_endian_detail::Bits<T>;
  static_assert(sizeof(Bits) == sizeof(T));
  const Bits bits = boost::endian::endian_load<Bits, sizeof(T), boost::endian::order::little>(p);
  return std::bit_cast<T>(bits);
}

// Writes the field into the sizeof(T) bytes at p.
template <LittleEndianField T>
void store_little(std::uint8_t* p, T value) {
  using Bits = little_endian_detail::Bits<T>;
  static_assert(sizeof(Bits) == sizeof(T));
  boost::endian::endian_store<Bits, sizeof(T), boost::endian::order::little>(
      p, std::bit_cast<Bits>(value));
}

// Appends the field's sizeof(T) bytes to `out`.
template <LittleEndianField T>
void append_little(std::vector<std::uint8_t>& out, T value) {
  std::uint8_t bytes[sizeof(T)];
  store_little<T>(bytes, value);
  out.insert(out.end(), bytes, bytes + sizeof(T));
}

// A cursor over little-endian fields; a read or skip past the end fails and moves nothing.
class LittleEndianReader {
 public:
  explicit LittleEndianReader(std::span<const std::uint8_t> bytes) : bytes_(bytes) {}

  // False, `value` untouched, when fewer than sizeof(T) bytes remain.
  template <LittleEndianField T>
  bool read(T& value) {
    if (remaining() < sizeof(T)) return false;
    value = load_little<T>(bytes_.data() + offset_);
    offset_ += sizeof(T);
    return true;
  }

  template <LittleEndianField T>
  [[nodiscard]] std::optional<T> read() {
    T value{};
    if (!read(value)) return std::nullopt;
    return value;
  }

  [[nodiscard]] bool skip(std::size_t count) {
    if (remaining() < count) return false;
    offset_ += count;
    return true;
  }

  std::size_t remaining() const { return bytes_.size() - offset_; }
  std::size_t offset() const { return offset_; }

 private:
  std::span<const std::uint8_t> bytes_;
  std::size_t offset_ = 0;
};

}  // namespace echoslice::io
