// JPEG both ways through libjpeg-turbo: what a stream client decodes is the frame encoded,
// within JPEG's error, and bad bytes are errors, never a crash.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "echoslice/daemon/serve/frame_encoder.hpp"

namespace echoslice::daemon {
namespace {

using ::testing::HasSubstr;

io::RgbaImage gradient(std::uint32_t width, std::uint32_t height) {
  io::RgbaImage image;
  image.width = width;
  image.height = height;
  image.pixels.resize(std::size_t{4} * width * height);
  for (std::uint32_t y = 0; y < height; ++y) {
    for (std::uint32_t x = 0; x < width; ++x) {
      std::uint8_t* p = image.at(x, y);
      p[0] = static_cast<std::uint8_t>(x * 255 / (width - 1));
      p[1] = static_cast<std::uint8_t>(y * 255 / (height - 1));
      p[2] = 90;
      p[3] = 255;
    }
  }
  return image;
}

TEST(FrameEncoder, AJpegDecodesToTheEncodedImageWithinItsError) {
  const io::RgbaImage image = gradient(64, 40);
  const auto jpeg = encode_jpeg(image, 90);
  ASSERT_TRUE(jpeg) << jpeg.error().message;
  const auto decoded = decode_jpeg(jpeg.value());
  ASSERT_TRUE(decoded) << decoded.error().message;
  ASSERT_EQ(decoded.value().width, 64u);
  ASSERT_EQ(decoded.value().height, 40u);
  // A smooth gradient at quality 90 (measured: at most 5 levels off, under 1 on average):
  // bounds with room for another libjpeg-turbo's rounding; the alpha is the decoder's 255.
  int worst = 0;
  double sum = 0.0;
  for (std::size_t i = 0; i < image.pixels.size(); ++i) {
    const int d = std::abs(int(image.pixels[i]) - int(decoded.value().pixels[i]));
    worst = std::max(worst, d);
    sum += d;
  }
  EXPECT_LE(worst, 8);
  EXPECT_LT(sum / static_cast<double>(image.pixels.size()), 1.5);
}

TEST(FrameEncoder, BadJpegBytesAreErrorsAndOversizedImagesAreRefusedBeforeDecoding) {
  const auto jpeg = encode_jpeg(gradient(64, 40), 90);
  ASSERT_TRUE(jpeg);
  const auto truncated = decode_jpeg(std::string_view(jpeg.value()).substr(0, 20));
  ASSERT_FALSE(truncated);
  EXPECT_THAT(truncated.error().message, HasSubstr("jpeg: "));
  EXPECT_FALSE(decode_jpeg("not a jpeg at all"));
  EXPECT_FALSE(decode_jpeg(""));
  const auto oversized = decode_jpeg(jpeg.value(), 32);
  ASSERT_FALSE(oversized);
  EXPECT_THAT(oversized.error().message, HasSubstr("64×40 pixels (at most 32 a side)"));
}

}  // namespace
}  // namespace echoslice::daemon
