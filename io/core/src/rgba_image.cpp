#include "echoslice/io/core/rgba_image.hpp"

#include <system_error>

#include <OpenImageIO/imageio.h>
#include <fmt/format.h>

namespace echoslice::io {

Status write_image(const std::filesystem::path& file, const RgbaImage& image) {
  ECHOSLICE_ASSERT(image.pixels.size() == std::size_t{image.width} * image.height * 4,
                   "RGBA payload must match the dimensions");
  std::filesystem::path partial = file;
  partial.replace_extension(".partial" + file.extension().string());
  auto output = OIIO::ImageOutput::create(partial.string());
  if (!output) {
    return Error{
        fmt::format("{}: cannot write images of this type: {}", file.string(), OIIO::geterror())};
  }
  const OIIO::ImageSpec spec(static_cast<int>(image.width), static_cast<int>(image.height), 4,
                             OIIO::TypeDesc::UINT8);
  if (!output->open(partial.string(), spec) ||
      !output->write_image(OIIO::TypeDesc::UINT8, image.pixels.data()) || !output->close()) {
    return Error{fmt::format("{}: cannot write image: {}", file.string(), output->geterror())};
  }
  std::error_code ec;
  std::filesystem::rename(partial, file, ec);
  if (ec)
    return Error{fmt::format("{}: cannot rename into place: {}", file.string(), ec.message())};
  return Success{};
}

Result<RgbaImage> read_image(const std::filesystem::path& file) {
  auto input = OIIO::ImageInput::open(file.string());
  if (!input)
    return Error{fmt::format("{}: cannot read image: {}", file.string(), OIIO::geterror())};
  const OIIO::ImageSpec& spec = input->spec();
  RgbaImage image;
  image.width = static_cast<std::uint32_t>(spec.width);
  image.height = static_cast<std::uint32_t>(spec.height);
  image.pixels.assign(std::size_t{image.width} * image.height * 4, 255);
  const int channels = std::min(spec.nchannels, 4);
  if (!input->read_image(0, 0, 0, channels, OIIO::TypeDesc::UINT8, image.pixels.data(), 4)) {
    return Error{fmt::format("{}: cannot read pixels: {}", file.string(), input->geterror())};
  }
  return image;
}

}  // namespace echoslice::io
