#pragma once
// The header of a PLUS sequence metafile, MetaImage or NRRD: its fields, each frame's
// Seq_FrameNNNN_ fields, where the pixel data starts, and the pixel types each format names.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "echoslice/io/core/pixel_format.hpp"
#include "echoslice/io/core/result.hpp"

namespace echoslice::io::detail {

std::string lower(std::string text);

// The numbers of a header value, or none when any word is not a finite number.
std::optional<std::vector<double>> numbers(const std::string& value);

struct PlusHeader {
  std::map<std::string, std::string> fields;  // everything but the frame fields
  std::map<std::size_t, std::map<std::string, std::string>> frames;
  std::uint64_t data_offset = 0;
  bool nrrd = false;
};

// MetaImage: `Key = Value` lines up to and including ElementDataFile. NRRD: a magic line,
// `key: value` fields and `key:=value` pairs up to a blank line.
Result<PlusHeader> read_header(const std::filesystem::path& file);

std::optional<PixelFormat> metaimage_type(const std::string& type);
std::optional<PixelFormat> nrrd_type(const std::string& type);

}  // namespace echoslice::io::detail
