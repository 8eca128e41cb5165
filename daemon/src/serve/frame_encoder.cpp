#include "echoslice/daemon/serve/frame_encoder.hpp"

#include <cstdio>
#include <cstdlib>
#include <vector>

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>
#include <fmt/format.h>
#include <jpeglib.h>
#include <csetjmp>

namespace echoslice::daemon {

namespace {

// libjpeg's default error handler exits the process; this one returns to encode_jpeg.
struct JpegErrors {
  jpeg_error_mgr manager;
  std::jmp_buf back;
  char message[JMSG_LENGTH_MAX];
};

[[noreturn]] void jpeg_failed(j_common_ptr info) {
  auto* errors = reinterpret_cast<JpegErrors*>(info->err);
  (*info->err->format_message)(info, errors->message);
  std::longjmp(errors->back, 1);
}

}  // namespace

io::Result<std::string> encode_jpeg(const io::RgbaImage& image, int quality) {
  if (image.width == 0 || image.height == 0 ||
      image.pixels.size() != std::size_t{4} * image.width * image.height) {
    return io::Error{
        fmt::format("jpeg: a {}×{} image with {} bytes (must be 4 per pixel, not empty)",
                    image.width, image.height, image.pixels.size())};
  }
  // No object with a destructor between setjmp and the longjmp's return.
  jpeg_compress_struct info{};
  JpegErrors errors{};
  unsigned char* out = nullptr;
  unsigned long size = 0;
  info.err = jpeg_std_error(&errors.manager);
  errors.manager.error_exit = jpeg_failed;
  if (setjmp(errors.back) != 0) {
    jpeg_destroy_compress(&info);
    std::free(out);
    return io::Error{fmt::format("jpeg: {}", errors.message)};
  }
  jpeg_create_compress(&info);
  jpeg_mem_dest(&info, &out, &size);
  info.image_width = image.width;
  info.image_height = image.height;
  info.input_components = 4;
  info.in_color_space = JCS_EXT_RGBA;  // libjpeg-turbo drops alpha itself
  jpeg_set_defaults(&info);
  jpeg_set_quality(&info, quality, TRUE);
  jpeg_start_compress(&info, TRUE);
  while (info.next_scanline < info.image_height) {
    // libjpeg's API is not const-correct; it only reads the row.
    JSAMPROW row = const_cast<JSAMPROW>(image.at(0, info.next_scanline));
    jpeg_write_scanlines(&info, &row, 1);
  }
  jpeg_finish_compress(&info);
  jpeg_destroy_compress(&info);
  std::string bytes(reinterpret_cast<const char*>(out), size);
  std::free(out);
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

namespace {

// One step of a decompression, returning false when libjpeg failed: each step has its own
// setjmp, and no C++ object lives in a frame libjpeg may jump out of.
template <class Step>
bool jpeg_step(JpegErrors& errors, Step&& step) {
  if (setjmp(errors.back) != 0) return false;
  step();
  return true;
}

}  // namespace

io::Result<io::RgbaImage> decode_jpeg(std::string_view bytes, std::uint32_t max_side) {
  jpeg_decompress_struct info{};
  JpegErrors errors{};
  info.err = jpeg_std_error(&errors.manager);
  errors.manager.error_exit = jpeg_failed;
  const auto failed = [&] {
    jpeg_destroy_decompress(&info);
    return io::Error{fmt::format("jpeg: {}", errors.message)};
  };
  if (!jpeg_step(errors, [&] {
        jpeg_create_decompress(&info);
        // libjpeg's API is not const-correct; it only reads the input.
        jpeg_mem_src(&info, reinterpret_cast<const unsigned char*>(bytes.data()),
                     static_cast<unsigned long>(bytes.size()));
        jpeg_read_header(&info, TRUE);
      })) {
    return failed();
  }
  if (info.image_width == 0 || info.image_height == 0 || info.image_width > max_side ||
      info.image_height > max_side) {
    const std::uint32_t w = info.image_width, h = info.image_height;
    jpeg_destroy_decompress(&info);
    return io::Error{fmt::format("jpeg: {}×{} pixels (at most {} a side)", w, h, max_side)};
  }
  io::RgbaImage image;
  image.width = info.image_width;
  image.height = info.image_height;
  image.pixels.resize(std::size_t{4} * image.width * image.height);
  unsigned char* const pixels = image.pixels.data();
  const std::size_t row_bytes = std::size_t{4} * image.width;
  if (!jpeg_step(errors, [&] {
        info.out_color_space = JCS_EXT_RGBA;  // libjpeg-turbo adds the alpha (255)
        jpeg_start_decompress(&info);
        while (info.output_scanline < info.output_height) {
          JSAMPROW row = pixels + info.output_scanline * row_bytes;
          jpeg_read_scanlines(&info, &row, 1);
        }
        jpeg_finish_decompress(&info);
      })) {
    return failed();
  }
  jpeg_destroy_decompress(&info);
  return image;
}

}  // namespace echoslice::daemon
