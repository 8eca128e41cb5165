// Bitmaps of each OpenImageIO pixel type, written by OpenImageIO itself, read as scans:
// intensities normalised as docs/formats.md says (u8 / 255, u16 / 65535, float as stored).

#include <cstring>

#include <Imath/half.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "echoslice/io/survey/scan_files.hpp"
#include "fixtures/temp_dir.hpp"
#include "reference/oiio_bitmaps.hpp"

namespace echoslice::io {
namespace {

using echoslice::testing::TempDir;
using echoslice::testing::write_file;
using echoslice::testing::write_oiio_image;
using ::testing::HasSubstr;

constexpr int kWidth = 5;
constexpr int kHeight = 3;

// Writes a header for a 5 × 3 Cartesian scan beside `bitmap` and reads the pair.
Result<ScanRead> read_with_header(const TempDir& dir, const std::string& bitmap) {
  write_file(dir / "000001.toml",
             "timestamp = 1.5\n"
             "pose = [1, 0, 0, 0,  0, 1, 0, 0,  0, 0, 1, 0,  0, 0, 0, 1]\n"
             "[geometry]\ntype = \"cartesian\"\nspacing = [0.001, 0.001]\n");
  ScanFilePair files;
  files.number = 1;
  files.header = dir / "000001.toml";
  files.bitmap = dir / bitmap;
  return read_scan_files(files, SurveyManifest{});
}

TEST(BitmapPixelTypes, Uint8PngNormalisedBy255) {
  TempDir dir;
  std::vector<std::uint8_t> values(kWidth * kHeight);
  for (std::size_t i = 0; i < values.size(); ++i) values[i] = static_cast<std::uint8_t>(i * 17);
  write_oiio_image(dir / "a.png", kWidth, kHeight, 1, OIIO::TypeDesc::UINT8, values);
  auto read = read_with_header(dir, "a.png");
  ASSERT_TRUE(read.ok()) << read.error().message;
  const Scan& scan = read->scan;
  EXPECT_EQ(scan.pixel_format, PixelFormat::U8);
  ASSERT_EQ(scan.width, 5u);
  ASSERT_EQ(scan.height, 3u);
  // Row 1, column 4 is value index 9: 153 / 255.
  EXPECT_FLOAT_EQ(scan.intensity(4, 1), 153.0f / 255.0f);
  EXPECT_FLOAT_EQ(scan.intensity(0, 0), 0.0f);
}

TEST(BitmapPixelTypes, Uint16PngAndTiffNormalisedBy65535) {
  for (const char* name : {"b.png", "b.tif"}) {
    TempDir dir;
    std::vector<std::uint16_t> values(kWidth * kHeight);
    for (std::size_t i = 0; i < values.size(); ++i)
      values[i] = static_cast<std::uint16_t>(i * 4000 + 7);
    write_oiio_image(dir / name, kWidth, kHeight, 1, OIIO::TypeDesc::UINT16, values);
    auto read = read_with_header(dir, name);
    ASSERT_TRUE(read.ok()) << read.error().message;
    EXPECT_EQ(read->scan.pixel_format, PixelFormat::U16) << name;
    EXPECT_FLOAT_EQ(read->scan.intensity(2, 2), (12 * 4000 + 7) / 65535.0f) << name;
  }
}

TEST(BitmapPixelTypes, FloatExrAndTiffAsStored) {
  for (const char* name : {"c.exr", "c.tif"}) {
    TempDir dir;
    std::vector<float> values(kWidth * kHeight);
    for (std::size_t i = 0; i < values.size(); ++i)
      values[i] = 0.1f * static_cast<float>(i) - 0.25f;
    write_oiio_image(dir / name, kWidth, kHeight, 1, OIIO::TypeDesc::FLOAT, values);
    auto read = read_with_header(dir, name);
    ASSERT_TRUE(read.ok()) << read.error().message;
    EXPECT_EQ(read->scan.pixel_format, PixelFormat::F32) << name;
    EXPECT_EQ(read->scan.intensity(3, 2), values[13]) << name;  // bit-exact, not normalised
  }
}

TEST(BitmapPixelTypes, HalfExrWidenedToFloat) {
  TempDir dir;
  std::vector<Imath::half> values(kWidth * kHeight);
  for (std::size_t i = 0; i < values.size(); ++i)
    values[i] = Imath::half(0.125f * static_cast<float>(i));
  write_oiio_image(dir / "d.exr", kWidth, kHeight, 1, OIIO::TypeDesc::HALF, values);
  auto read = read_with_header(dir, "d.exr");
  ASSERT_TRUE(read.ok()) << read.error().message;
  EXPECT_EQ(read->scan.pixel_format, PixelFormat::F32);
  EXPECT_EQ(read->scan.intensity(1, 1), 0.75f);  // index 6 · 0.125, exact in half
}

TEST(BitmapPixelTypes, RejectsColourImages) {
  TempDir dir;
  std::vector<std::uint8_t> rgb(kWidth * kHeight * 3, 100);
  write_oiio_image(dir / "rgb.png", kWidth, kHeight, 3, OIIO::TypeDesc::UINT8, rgb);
  auto read = read_with_header(dir, "rgb.png");
  ASSERT_FALSE(read.ok());
  EXPECT_THAT(read.error().message,
              HasSubstr("rgb.png: bitmap has 3 channels (scans are greyscale: 1 channel)"));
}

TEST(BitmapPixelTypes, RejectsUnsupportedPixelTypes) {
  TempDir dir;
  std::vector<std::uint32_t> values(kWidth * kHeight, 70000);
  write_oiio_image(dir / "e.tif", kWidth, kHeight, 1, OIIO::TypeDesc::UINT32, values);
  auto read = read_with_header(dir, "e.tif");
  ASSERT_FALSE(read.ok());
  EXPECT_THAT(read.error().message,
              HasSubstr("e.tif: pixel type uint is not supported (uint8, uint16, half, float)"));
}

TEST(BitmapPixelTypes, RejectsFilesThatAreNotImages) {
  TempDir dir;
  write_file(dir / "f.png", "this is not a PNG");
  auto read = read_with_header(dir, "f.png");
  ASSERT_FALSE(read.ok());
  EXPECT_THAT(read.error().message, HasSubstr("f.png: cannot read bitmap"));
}

}  // namespace
}  // namespace echoslice::io
