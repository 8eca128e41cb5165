#include "bitmap_file.hpp"

#include <system_error>

#include <OpenImageIO/imageio.h>
#include <fmt/format.h>

#include "echoslice/io/core/assert.hpp"

namespace echoslice::io::detail {

namespace {

OIIO::TypeDesc type_of(PixelFormat format) {
  switch (format) {
    case PixelFormat::U8:
      return OIIO::TypeDesc::UINT8;
    case PixelFormat::U16:
      return OIIO::TypeDesc::UINT16;
    case PixelFormat::F32:
      return OIIO::TypeDesc::FLOAT;
  }
  ECHOSLICE_ASSERT(false, "unsupported pixel format");
  return OIIO::TypeDesc::UNKNOWN;
}

std::string oiio_error(const std::string& fallback) {
  std::string message = OIIO::geterror();
  return message.empty() ? fallback : message;
}

}  // namespace

Result<Bitmap> read_bitmap(const std::filesystem::path& file) {
  const std::string name = file.string();
  auto input = OIIO::ImageInput::open(name);
  if (!input) {
    return Error{fmt::format("{}: cannot read bitmap: {}", name, oiio_error("unknown format"))};
  }
  const OIIO::ImageSpec& spec = input->spec();
  if (spec.nchannels != 1) {
    return Error{fmt::format("{}: bitmap has {} channels (scans are greyscale: 1 channel)", name,
                             spec.nchannels)};
  }
  if (spec.deep || spec.depth > 1) {
    return Error{fmt::format("{}: bitmap is a deep or volume image (scans are 2D)", name)};
  }
  if (spec.width <= 0 || spec.height <= 0) {
    return Error{
        fmt::format("{}: bitmap is {}×{} (must be at least 1×1)", name, spec.width, spec.height)};
  }
  Bitmap bitmap;
  switch (spec.format.basetype) {
    case OIIO::TypeDesc::UINT8:
      bitmap.pixel_format = PixelFormat::U8;
      break;
    case OIIO::TypeDesc::UINT16:
      bitmap.pixel_format = PixelFormat::U16;
      break;
    case OIIO::TypeDesc::HALF:
    case OIIO::TypeDesc::FLOAT:
      bitmap.pixel_format = PixelFormat::F32;
      break;
    default:
      return Error{fmt::format("{}: pixel type {} is not supported (uint8, uint16, half, float)",
                               name, spec.format.c_str())};
  }
  bitmap.width = static_cast<std::uint32_t>(spec.width);
  bitmap.height = static_cast<std::uint32_t>(spec.height);
  bitmap.pixels.resize(static_cast<std::size_t>(bitmap.width) * bitmap.height *
                       bytes_per_pixel(bitmap.pixel_format));
  if (!input->read_image(0, 0, 0, 1, type_of(bitmap.pixel_format), bitmap.pixels.data())) {
    return Error{fmt::format("{}: cannot read pixels: {}", name, oiio_error(input->geterror()))};
  }
  return bitmap;
}

Status write_bitmap(const std::filesystem::path& file, std::uint32_t width, std::uint32_t height,
                    PixelFormat pixel_format, const std::vector<std::uint8_t>& pixels) {
  ECHOSLICE_ASSERT(
      pixels.size() == static_cast<std::size_t>(width) * height * bytes_per_pixel(pixel_format),
      "payload must match the dimensions");
  std::filesystem::path partial = file;
  partial.replace_extension(".partial" + file.extension().string());
  const std::string name = partial.string();
  auto output = OIIO::ImageOutput::create(name);
  if (!output) {
    return Error{fmt::format("{}: cannot create bitmap: {}", name, oiio_error("unknown format"))};
  }
  OIIO::ImageSpec spec(static_cast<int>(width), static_cast<int>(height), 1, type_of(pixel_format));
  spec.channelnames = {"Y"};
  if (file.extension() == ".exr" || file.extension() == ".tif") {
    spec.attribute("compression", "zip");  // lossless; keeps float bit patterns
  }
  if (!output->open(name, spec)) {
    return Error{fmt::format("{}: cannot open for writing: {}", name, output->geterror())};
  }
  if (!output->write_image(type_of(pixel_format), pixels.data())) {
    return Error{fmt::format("{}: cannot write pixels: {}", name, output->geterror())};
  }
  if (!output->close()) {
    return Error{fmt::format("{}: cannot finish writing: {}", name, output->geterror())};
  }
  std::error_code ec;
  std::filesystem::rename(partial, file, ec);
  if (ec) {
    return Error{fmt::format("{}: cannot rename into place: {}", file.string(), ec.message())};
  }
  return Success{};
}

}  // namespace echoslice::io::detail
