// Reads a PLUS sequence header line by line up to the pixel data, sorting the per-frame
// Seq_FrameNNNN_ fields from the rest; the pixel types MetaImage and NRRD name.

#include "plus_header.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <fstream>
#include <sstream>
#include <string_view>

#include <fmt/format.h>

#include "recording_support.hpp"

namespace echoslice::io::detail {

namespace {

std::string trimmed(std::string_view text) {
  std::size_t begin = 0;
  std::size_t end = text.size();
  while (begin < end && std::isspace(static_cast<unsigned char>(text[begin]))) ++begin;
  while (end > begin && std::isspace(static_cast<unsigned char>(text[end - 1]))) --end;
  return std::string(text.substr(begin, end - begin));
}

std::vector<std::string> words(const std::string& text) {
  std::istringstream in(text);
  std::vector<std::string> out;
  std::string word;
  while (in >> word) out.push_back(word);
  return out;
}

// Seq_FrameNNNN_Name → (NNNN, Name).
bool split_frame_key(const std::string& key, std::size_t& frame, std::string& name) {
  static constexpr std::string_view kPrefix = "Seq_Frame";
  if (key.rfind(kPrefix, 0) != 0) return false;
  std::size_t i = kPrefix.size();
  std::size_t digits_end = i;
  while (digits_end < key.size() && std::isdigit(static_cast<unsigned char>(key[digits_end]))) {
    ++digits_end;
  }
  if (digits_end == i || digits_end >= key.size() || key[digits_end] != '_') return false;
  // More digits than a size holds is no frame of a file that fits on a disk: a plain field.
  const auto [end, error] = std::from_chars(key.data() + i, key.data() + digits_end, frame);
  if (error != std::errc() || end != key.data() + digits_end) return false;
  name = key.substr(digits_end + 1);
  return !name.empty();
}

void add_field(PlusHeader& header, const std::string& key, const std::string& value) {
  std::size_t frame = 0;
  std::string name;
  if (split_frame_key(key, frame, name)) {
    header.frames[frame][name] = value;
  } else {
    header.fields[key] = value;
  }
}

}  // namespace

std::string lower(std::string text) {
  std::transform(text.begin(), text.end(), text.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return text;
}

std::optional<std::vector<double>> numbers(const std::string& value) {
  std::vector<double> out;
  for (const std::string& word : words(value)) {
    auto number = detail::parse_double(word);
    if (!number) return std::nullopt;
    out.push_back(*number);
  }
  return out;
}

Result<PlusHeader> read_header(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) return Error{fmt::format("{}: cannot open for reading", file.string())};
  PlusHeader header;
  std::string line;
  std::uint64_t offset = 0;
  int line_number = 0;
  bool first = true;
  while (std::getline(in, line)) {
    ++line_number;
    offset += line.size() + 1;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (first) {
      first = false;
      if (line.rfind("NRRD", 0) == 0) {
        header.nrrd = true;
        continue;
      }
    }
    if (header.nrrd) {
      if (line.empty()) {
        header.data_offset = offset;
        return header;
      }
      if (line[0] == '#') continue;
      if (const std::size_t pair = line.find(":="); pair != std::string::npos) {
        add_field(header, trimmed(line.substr(0, pair)), trimmed(line.substr(pair + 2)));
      } else if (const std::size_t colon = line.find(": "); colon != std::string::npos) {
        header.fields[lower(trimmed(line.substr(0, colon)))] = trimmed(line.substr(colon + 2));
      } else {
        return Error{
            fmt::format("{}:{}: NRRD header line is neither `field: value` nor "
                        "`key:=value`: {:.60}",
                        file.string(), line_number, line)};
      }
      continue;
    }
    const std::size_t equals = line.find('=');
    if (equals == std::string::npos) {
      return Error{
          fmt::format("{}:{}: header line is not `Key = Value` (a MetaImage header ends with "
                      "ElementDataFile): {:.60}",
                      file.string(), line_number, line)};
    }
    const std::string key = trimmed(line.substr(0, equals));
    const std::string value = trimmed(line.substr(equals + 1));
    add_field(header, key, value);
    if (key == "ElementDataFile") {
      header.data_offset = offset;
      return header;
    }
  }
  return Error{
      fmt::format("{}: the header never ends ({}; the file holds no pixel data)", file.string(),
                  header.nrrd ? "no blank line after the NRRD fields" : "no ElementDataFile line")};
}

std::optional<PixelFormat> metaimage_type(const std::string& type) {
  if (type == "MET_UCHAR") return PixelFormat::U8;
  if (type == "MET_USHORT") return PixelFormat::U16;
  if (type == "MET_FLOAT") return PixelFormat::F32;
  return std::nullopt;
}

std::optional<PixelFormat> nrrd_type(const std::string& type) {
  const std::string t = lower(type);
  if (t == "uchar" || t == "unsigned char" || t == "uint8" || t == "uint8_t") {
    return PixelFormat::U8;
  }
  if (t == "ushort" || t == "unsigned short" || t == "unsigned short int" || t == "uint16" ||
      t == "uint16_t") {
    return PixelFormat::U16;
  }
  if (t == "float") return PixelFormat::F32;
  return std::nullopt;
}

}  // namespace echoslice::io::detail
