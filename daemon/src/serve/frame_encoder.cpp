#include "echoslice/daemon/serve/frame_encoder.hpp"

#include <cstdlib>
#include <memory>
#include <vector>

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>
#include <fmt/format.h>
#include <turbojpeg.h>

namespace echoslice::daemon {

namespace {

// A TurboJPEG instance, destroyed with its owner; its errors are values (tjGetErrorStr2), not
// the jumps of libjpeg's own API.
struct TurboJpegDeleter {
  void operator()(void* handle) const { tjDestroy(handle); }
};
using TurboJpeg = std::unique_ptr<void, TurboJpegDeleter>;

io::Error turbojpeg_error(tjhandle handle) {
  return io::Error{fmt::format("jpeg: {}", tjGetErrorStr2(handle))};
}

}  // namespace

io::Result<std::string> encode_jpeg(const io::RgbaImage& image, int quality) {
  if (image.width == 0 || image.height == 0 ||
      image.pixels.size() != std::size_t{4} * image.width * image.height) {
    return io::Error{
        fmt::format("jpeg: a {}×{} image with {} bytes (must be 4 per pixel, not empty)",
                    image.width, image.height, image.pixels.size())};
  }
  const TurboJpeg compressor(tjInitCompress());
  if (!compressor) return io::Error{fmt::format("jpeg: {}", tjGetErrorStr2(nullptr))};
  unsigned char* out = nullptr;
  unsigned long size = 0;
  // 4:2:0, as libjpeg's defaults; the alpha channel is dropped.
  if (tjCompress2(compressor.get(), image.pixels.data(), static_cast<int>(image.width), 0,
                  static_cast<int>(image.height), TJPF_RGBA, &out, &size, TJSAMP_420, quality,
                  0) != 0) {
    tjFree(out);
    return turbojpeg_error(compressor.get());
  }
  std::string bytes(reinterpret_cast<const char*>(out), size);
  tjFree(out);
  return bytes;
}

io::Result<std::string> encode_png(const io::RgbaImage& image) {
  if (image.width == 0 || image.height == 0 ||
      image.pixels.size() != std::size_t{4} * image.width * image.height) {
    return io::Error{
        fmt::format("png: a {}×{} image with {} bytes (must be 4 per pixel, not empty)",
                    image.width, image.height, image.pixels.size())};
  }
  std::vector<unsigned char> buffer;
  OIIO::Filesystem::IOVecOutput proxy(buffer);
  auto output = OIIO::ImageOutput::create("png");
  if (!output) return io::Error{fmt::format("png: no OpenImageIO writer: {}", OIIO::geterror())};
  const OIIO::ImageSpec spec(static_cast<int>(image.width), static_cast<int>(image.height), 4,
                             OIIO::TypeDesc::UINT8);
  if (!output->set_ioproxy(&proxy) || !output->open("frame.png", spec) ||
      !output->write_image(OIIO::TypeDesc::UINT8, image.pixels.data()) || !output->close()) {
    return io::Error{fmt::format("png: {}", output->geterror())};
  }
  return std::string(buffer.begin(), buffer.end());
}

io::Result<io::RgbaImage> decode_jpeg(std::string_view bytes, std::uint32_t max_side) {
  const TurboJpeg decompressor(tjInitDecompress());
  if (!decompressor) return io::Error{fmt::format("jpeg: {}", tjGetErrorStr2(nullptr))};
  // TurboJPEG's API is not const-correct; it only reads the input.
  auto* const data = reinterpret_cast<unsigned char*>(const_cast<char*>(bytes.data()));
  const auto size = static_cast<unsigned long>(bytes.size());
  int width = 0, height = 0, subsampling = 0, colour_space = 0;
  if (tjDecompressHeader3(decompressor.get(), data, size, &width, &height, &subsampling,
                          &colour_space) != 0) {
    return turbojpeg_error(decompressor.get());
  }
  if (width <= 0 || height <= 0 || static_cast<std::uint32_t>(width) > max_side ||
      static_cast<std::uint32_t>(height) > max_side) {
    return io::Error{fmt::format("jpeg: {}×{} pixels (at most {} a side)", width, height,
                                 max_side)};
  }
  io::RgbaImage image;
  image.width = static_cast<std::uint32_t>(width);
  image.height = static_cast<std::uint32_t>(height);
  image.pixels.resize(std::size_t{4} * image.width * image.height);
  // RGBA with alpha 255. A warning (data that ends early) leaves the rest grey, as libjpeg
  // does; an error is refused.
  if (tjDecompress2(decompressor.get(), data, size, image.pixels.data(), width, 0, height,
                    TJPF_RGBA, 0) != 0 &&
      tjGetErrorCode(decompressor.get()) == TJERR_FATAL) {
    return turbojpeg_error(decompressor.get());
  }
  return image;
}

}  // namespace echoslice::daemon
