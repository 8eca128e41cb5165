// Little-endian fields: known byte patterns (least significant byte first; IEEE-754 binary32
// and binary64 for float and double) read as their values and written back as the same bytes,
// and the cursor refuses what runs past its end.

#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include <gtest/gtest.h>

#include "echoslice/io/core/little_endian.hpp"

namespace echoslice::io {
namespace {

using Bytes = std::vector<std::uint8_t>;

template <class T>
Bytes appended(T value) {
  Bytes out;
  append_little<T>(out, value);
  return out;
}

TEST(LittleEndian, IntegersReadLeastSignificantByteFirst) {
  const Bytes u16{0x34, 0x12};
  const Bytes u32{0x78, 0x56, 0x34, 0x12};
  const Bytes u64{0xef, 0xcd, 0xab, 0x89, 0x67, 0x45, 0x23, 0x01};
  const Bytes minus_two_i32{0xfe, 0xff, 0xff, 0xff};
  const Bytes minus_two_i16{0xfe, 0xff};
  EXPECT_EQ(load_little<std::uint8_t>(u32.data()), 0x78u);
  EXPECT_EQ(load_little<std::int8_t>(minus_two_i16.data()), -2);
  EXPECT_EQ(load_little<std::uint16_t>(u16.data()), 0x1234u);
  EXPECT_EQ(load_little<std::uint32_t>(u32.data()), 0x12345678u);
  EXPECT_EQ(load_little<std::uint64_t>(u64.data()), 0x0123456789abcdefull);
  EXPECT_EQ(load_little<std::int16_t>(minus_two_i16.data()), -2);
  EXPECT_EQ(load_little<std::int32_t>(minus_two_i32.data()), -2);
}

TEST(LittleEndian, FloatsReadAsTheirIeeeBitPatterns) {
  const Bytes one_f32{0x00, 0x00, 0x80, 0x3f};                          // 0x3F800000
  const Bytes minus_half_f32{0x00, 0x00, 0x00, 0xbf};                   // 0xBF000000
  const Bytes one_f64{0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0xf0, 0x3f};  // 0x3FF0000000000000
  const Bytes minus_two_f64{0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0xc0};
  EXPECT_EQ(load_little<float>(one_f32.data()), 1.0f);
  EXPECT_EQ(load_little<float>(minus_half_f32.data()), -0.5f);
  EXPECT_EQ(load_little<double>(one_f64.data()), 1.0);
  EXPECT_EQ(load_little<double>(minus_two_f64.data()), -2.0);
}

TEST(LittleEndian, ValuesAreWrittenAsTheirLittleEndianBytes) {
  EXPECT_EQ(appended<std::uint8_t>(0xab), (Bytes{0xab}));
  EXPECT_EQ(appended<std::uint16_t>(0x1234), (Bytes{0x34, 0x12}));
  EXPECT_EQ(appended<std::uint32_t>(0x12345678), (Bytes{0x78, 0x56, 0x34, 0x12}));
  EXPECT_EQ(appended<std::uint64_t>(0x0123456789abcdefull),
            (Bytes{0xef, 0xcd, 0xab, 0x89, 0x67, 0x45, 0x23, 0x01}));
  EXPECT_EQ(appended<std::int32_t>(-2), (Bytes{0xfe, 0xff, 0xff, 0xff}));
  EXPECT_EQ(appended<float>(1.0f), (Bytes{0x00, 0x00, 0x80, 0x3f}));
  EXPECT_EQ(appended<double>(-2.0), (Bytes{0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0xc0}));

  Bytes out{0xaa};  // appending keeps what is there
  append_little<std::uint16_t>(out, 0x0102);
  EXPECT_EQ(out, (Bytes{0xaa, 0x02, 0x01}));

  std::uint8_t at[6] = {0xaa, 0xaa, 0xaa, 0xaa, 0xaa, 0xaa};
  store_little<std::uint32_t>(at + 1, 0x12345678);
  EXPECT_EQ(Bytes(at, at + 6), (Bytes{0xaa, 0x78, 0x56, 0x34, 0x12, 0xaa}));
}

TEST(LittleEndianReader, ReadsFieldsInOrderAndRefusesToReadPastTheEnd) {
  const Bytes bytes{0x34, 0x12, 0x00, 0x00, 0x80, 0x3f, 0x07};
  LittleEndianReader in(bytes);
  std::uint16_t u16 = 0;
  ASSERT_TRUE(in.read(u16));
  EXPECT_EQ(u16, 0x1234u);
  EXPECT_EQ(in.read<float>(), 1.0f);
  EXPECT_EQ(in.offset(), 6u);
  EXPECT_EQ(in.remaining(), 1u);

  std::uint16_t past = 0xbeef;
  EXPECT_FALSE(in.read(past));
  EXPECT_EQ(past, 0xbeefu) << "a refused read leaves its target as it was";
  EXPECT_EQ(in.read<std::uint32_t>(), std::nullopt);
  EXPECT_EQ(in.offset(), 6u) << "a refused read does not move the cursor";
  EXPECT_EQ(in.read<std::uint8_t>(), 0x07u);
  EXPECT_EQ(in.remaining(), 0u);
  EXPECT_EQ(in.read<std::uint8_t>(), std::nullopt);
}

TEST(LittleEndianReader, SkipsWithinTheBytesOnly) {
  const Bytes bytes{0x01, 0x02, 0x03, 0x04};
  LittleEndianReader in(bytes);
  EXPECT_TRUE(in.skip(3));
  EXPECT_FALSE(in.skip(2));
  EXPECT_EQ(in.offset(), 3u);
  EXPECT_EQ(in.read<std::uint8_t>(), 0x04u);
  EXPECT_TRUE(in.skip(0));
  EXPECT_FALSE(in.skip(1));
}

TEST(LittleEndianReader, AnEmptySpanHoldsNothing) {
  LittleEndianReader in(std::span<const std::uint8_t>{});
  EXPECT_EQ(in.remaining(), 0u);
  EXPECT_EQ(in.read<std::uint8_t>(), std::nullopt);
}

}  // namespace
}  // namespace echoslice::io
