#include "echoslice/io/recordings/plus_sequence.hpp"

#include <algorithm>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>

#include <fmt/format.h>
#include <zlib.h>
#include <glm/geometric.hpp>
#include <glm/matrix.hpp>

#include "echoslice/io/core/timestamp_order.hpp"
#include "recording_support.hpp"

namespace echoslice::io {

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

std::string lower(std::string text) {
  std::transform(text.begin(), text.end(), text.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return text;
}

// The numbers of a header value, or none when any word is not a finite number.
std::optional<std::vector<double>> numbers(const std::string& value) {
  std::vector<double> out;
  for (const std::string& word : words(value)) {
    auto number = detail::parse_double(word);
    if (!number) return std::nullopt;
    out.push_back(*number);
  }
  return out;
}

struct Header {
  std::map<std::string, std::string> fields;  // everything but the frame fields
  std::map<std::size_t, std::map<std::string, std::string>> frames;
  std::uint64_t data_offset = 0;
  bool nrrd = false;
};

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

void add_field(Header& header, const std::string& key, const std::string& value) {
  std::size_t frame = 0;
  std::string name;
  if (split_frame_key(key, frame, name)) {
    header.frames[frame][name] = value;
  } else {
    header.fields[key] = value;
  }
}

// MetaImage: `Key = Value` lines up to and including ElementDataFile. NRRD: a magic line,
// `key: value` fields and `key:=value` pairs up to a blank line.
Result<Header> read_header(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) return Error{fmt::format("{}: cannot open for reading", file.string())};
  Header header;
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

Result<glm::dmat4> transform_of(const std::map<std::string, std::string>& fields,
                                const std::string& name, const std::string& where) {
  auto it = fields.find(name);
  if (it == fields.end()) return Error{fmt::format("{}: no {}", where, name)};
  auto values = numbers(it->second);
  if (!values || values->size() != 16) {
    return Error{fmt::format("{}: {} must be 16 numbers, is \"{:.80}\"", where, name, it->second)};
  }
  glm::dmat4 m(1.0);
  for (int i = 0; i < 16; ++i) set_pose_element(m, i, (*values)[static_cast<std::size_t>(i)]);
  return m;
}

// A status field that is absent counts as OK (PLUS omits it for some devices).
Status status_ok(const std::map<std::string, std::string>& fields, const std::string& name,
                 const std::string& where) {
  auto it = fields.find(name);
  if (it == fields.end() || it->second == "OK") return Success{};
  return Error{fmt::format("{}: {} is {} (only OK frames are used)", where, name, it->second)};
}

// Pixel data of consecutive frames, raw or through zlib (zlib or gzip headers).
class FrameStream {
 public:
  FrameStream(const std::filesystem::path& file, std::uint64_t offset,
              std::optional<std::uint64_t> compressed_size, bool compressed)
      : file_(file), in_(file, std::ios::binary), offset_(offset), compressed_(compressed) {
    in_.seekg(static_cast<std::streamoff>(offset));
    std::error_code ec;
    const std::uint64_t size = std::filesystem::file_size(file, ec);
    available_ = size > offset ? size - offset : 0;
    if (compressed_size) available_ = std::min(available_, *compressed_size);
    declared_ = compressed_size;
    if (compressed_) {
      std::memset(&zs_, 0, sizeof(zs_));
      zlib_ok_ = inflateInit2(&zs_, 15 + 32) == Z_OK;
    }
  }
  ~FrameStream() {
    if (compressed_ && zlib_ok_) inflateEnd(&zs_);
  }
  FrameStream(const FrameStream&) = delete;
  FrameStream& operator=(const FrameStream&) = delete;

  // Fills `frame` (its size is the frame's byte count); the error names the byte offset.
  Status next(std::vector<std::uint8_t>& frame, std::size_t index, std::size_t count) {
    return compressed_ ? next_compressed(frame, index, count) : next_raw(frame, index, count);
  }

 private:
  Status next_raw(std::vector<std::uint8_t>& frame, std::size_t index, std::size_t count) {
    const std::uint64_t start = consumed_;
    in_.read(reinterpret_cast<char*>(frame.data()), static_cast<std::streamsize>(frame.size()));
    const auto got = static_cast<std::uint64_t>(in_.gcount());
    consumed_ += got;
    if (got < frame.size()) {
      return Error{fmt::format(
          "{}: truncated at byte {}: frame {} of {} has {} of its {} bytes (the file ends; "
          "the frames before it are kept)",
          file_.string(), offset_ + start + got, index, count, got, frame.size())};
    }
    return Success{};
  }

  Status next_compressed(std::vector<std::uint8_t>& frame, std::size_t index, std::size_t count) {
    if (!zlib_ok_) return Error{fmt::format("{}: zlib could not be initialised", file_.string())};
    zs_.next_out = frame.data();
    zs_.avail_out = static_cast<uInt>(frame.size());
    while (zs_.avail_out > 0) {
      if (zs_.avail_in == 0) {
        const std::uint64_t left = available_ - consumed_;
        const std::size_t want = static_cast<std::size_t>(std::min<std::uint64_t>(left, 1 << 16));
        input_.resize(want);
        if (want > 0) in_.read(reinterpret_cast<char*>(input_.data()), want);
        const auto got = static_cast<std::size_t>(want > 0 ? in_.gcount() : 0);
        consumed_ += got;
        if (got == 0) {
          return Error{fmt::format(
              "{}: truncated at byte {}: the compressed pixel data ends in frame {} of {} "
              "({} of its {} bytes decoded{}; the frames before it are kept)",
              file_.string(), offset_ + consumed_, index, count, frame.size() - zs_.avail_out,
              frame.size(),
              declared_ ? fmt::format(", CompressedDataSize promises {} bytes", *declared_)
                        : std::string())};
        }
        zs_.next_in = input_.data();
        zs_.avail_in = static_cast<uInt>(got);
      }
      const int rc = inflate(&zs_, Z_NO_FLUSH);
      if (rc == Z_STREAM_END && zs_.avail_out > 0) {
        return Error{fmt::format(
            "{}: the compressed pixel data ends at byte {} after {} of {} frames (the header "
            "promises more frames than the data holds)",
            file_.string(), offset_ + consumed_ - zs_.avail_in, index, count)};
      }
      if (rc != Z_OK && rc != Z_STREAM_END && rc != Z_BUF_ERROR) {
        return Error{fmt::format("{}: corrupt compressed pixel data near byte {} in frame {}: {}",
                                 file_.string(), offset_ + consumed_ - zs_.avail_in, index,
                                 zs_.msg ? zs_.msg : "zlib error")};
      }
    }
    return Success{};
  }

  std::filesystem::path file_;
  std::ifstream in_;
  std::uint64_t offset_ = 0;
  std::uint64_t available_ = 0;
  std::optional<std::uint64_t> declared_;
  std::uint64_t consumed_ = 0;
  bool compressed_ = false;
  bool zlib_ok_ = false;
  z_stream zs_{};
  std::vector<std::uint8_t> input_;
};

void swap_in_place(std::vector<std::uint8_t>& bytes, std::size_t element) {
  for (std::size_t i = 0; i + element <= bytes.size(); i += element) {
    std::reverse(bytes.begin() + static_cast<std::ptrdiff_t>(i),
                 bytes.begin() + static_cast<std::ptrdiff_t>(i + element));
  }
}

}  // namespace

PlusFramePose plus_frame_pose(const glm::dmat4& probe_to_reference_mm,
                              const glm::dmat4& image_to_probe_mm) {
  PlusFramePose out;
  const glm::dmat4 image_to_reference_mm = probe_to_reference_mm * image_to_probe_mm;
  out.image_to_reference_mm = image_to_reference_mm;
  const glm::dvec3 c0(image_to_reference_mm[0]);
  const glm::dvec3 c1(image_to_reference_mm[1]);
  const glm::dvec3 c2(image_to_reference_mm[2]);
  // The scale is the calibration's: trackers are rigid, and their six-digit matrices would
  // otherwise make every frame's spacing differ in the seventh digit.
  out.spacing_m = {glm::length(glm::dvec3(image_to_probe_mm[0])) / 1000.0,
                   glm::length(glm::dvec3(image_to_probe_mm[1])) / 1000.0};
  const glm::dvec3 a = glm::normalize(c0);
  const glm::dvec3 b = glm::normalize(c1);
  out.shear_deg = 90.0 - std::acos(std::clamp(glm::dot(a, b), -1.0, 1.0)) * 180.0 / M_PI;
  // a + b and a − b are perpendicular for unit a, b; their bisectors are the nearest
  // perpendicular pair, each axis turned by half the shear.
  const glm::dvec3 p = glm::normalize(a + b);
  const glm::dvec3 q = glm::normalize(a - b);
  const glm::dvec3 e0 = glm::normalize(p + q);
  const glm::dvec3 e1 = glm::normalize(p - q);
  glm::dvec3 e2 = glm::cross(e0, e1);
  if (glm::dot(e2, c2) < 0.0) e2 = -e2;
  out.pose = glm::dmat4(1.0);
  out.pose[0] = glm::dvec4(e0, 0.0);
  out.pose[1] = glm::dvec4(e1, 0.0);
  out.pose[2] = glm::dvec4(e2, 0.0);
  out.pose[3] = glm::dvec4(glm::dvec3(image_to_reference_mm[3]) / 1000.0, 1.0);
  return out;
}

Result<PlusSequenceReader> PlusSequenceReader::open(const std::filesystem::path& file,
                                                    std::optional<PlusCalibration> calibration) {
  auto header = read_header(file);
  if (!header) return header.error();
  Header& h = header.value();
  PlusSequenceReader reader;
  reader.file_ = file;
  reader.calibration_ = std::move(calibration);
  auto field = [&](const std::string& key) -> const std::string* {
    auto it = h.fields.find(key);
    return it == h.fields.end() ? nullptr : &it->second;
  };
  std::vector<double> sizes;
  std::string data_file_name;
  if (h.nrrd) {
    const std::string* type = field("type");
    if (!type || !nrrd_type(*type)) {
      return Error{fmt::format("{}: NRRD type is \"{}\" (accepted: uchar, ushort, float)",
                               file.string(), type ? *type : "")};
    }
    reader.pixel_format_ = *nrrd_type(*type);
    const std::string* size_field = field("sizes");
    auto parsed = size_field ? numbers(*size_field) : std::nullopt;
    if (!parsed) return Error{fmt::format("{}: NRRD has no usable `sizes` field", file.string())};
    sizes = *parsed;
    const std::string encoding = field("encoding") ? lower(*field("encoding")) : "raw";
    if (encoding == "gzip" || encoding == "gz") {
      reader.compressed_ = true;
    } else if (encoding != "raw") {
      return Error{fmt::format("{}: NRRD encoding is \"{}\" (accepted: raw, gzip)", file.string(),
                               encoding)};
    }
    if (const std::string* endian = field("endian")) {
      reader.swap_bytes_ = (*endian == "big") != (std::endian::native == std::endian::big);
    }
    if (const std::string* spacings = field("spacings")) {
      if (auto s = numbers(*spacings); s && s->size() >= 2) {
        reader.element_spacing_mm_ = {(*s)[0], (*s)[1]};
      }
    }
    if (const std::string* detached = field("data file") ? field("data file") : field("datafile")) {
      data_file_name = *detached;
    }
  } else {
    const std::string* type = field("ElementType");
    if (!type || !metaimage_type(*type)) {
      return Error{
          fmt::format("{}: ElementType is \"{}\" (accepted: MET_UCHAR, MET_USHORT, MET_FLOAT)",
                      file.string(), type ? *type : "")};
    }
    reader.pixel_format_ = *metaimage_type(*type);
    if (const std::string* channels = field("ElementNumberOfChannels");
        channels && *channels != "1") {
      return Error{fmt::format("{}: ElementNumberOfChannels is {} (only 1 is accepted)",
                               file.string(), *channels)};
    }
    const std::string* dims = field("DimSize");
    auto parsed = dims ? numbers(*dims) : std::nullopt;
    if (!parsed) return Error{fmt::format("{}: no usable DimSize", file.string())};
    sizes = *parsed;
    const std::string* compressed = field("CompressedData");
    reader.compressed_ = compressed && lower(*compressed) == "true";
    if (const std::string* csize = field("CompressedDataSize"); reader.compressed_ && csize) {
      if (auto n = detail::parse_double(*csize); n && *n > 0) {
        reader.compressed_size_ = static_cast<std::uint64_t>(*n);
      }
    }
    const std::string* msb = field("BinaryDataByteOrderMSB");
    if (!msb) msb = field("ElementByteOrderMSB");
    if (msb) {
      reader.swap_bytes_ = (lower(*msb) == "true") != (std::endian::native == std::endian::big);
    }
    if (const std::string* spacing = field("ElementSpacing")) {
      if (auto s = numbers(*spacing); s && s->size() >= 2) {
        reader.element_spacing_mm_ = {(*s)[0], (*s)[1]};
      }
    }
    const std::string data = *field("ElementDataFile");
    if (data != "LOCAL") data_file_name = data;
  }
  if (sizes.size() < 2 || sizes.size() > 3 || sizes[0] < 1 || sizes[1] < 1 ||
      (sizes.size() == 3 && sizes[2] < 0)) {
    return Error{fmt::format(
        "{}: image size has {} dimensions (accepted: width height [frames], one channel)",
        file.string(), sizes.size())};
  }
  // Sizes are read as numbers: one beyond what the integers below hold is refused here, not
  // converted (found by fuzz_plus_sequence: a DimSize of 1e66).
  constexpr double kLargestSide = 1 << 20;
  constexpr double kMostFrames = 1e8;
  if (sizes[0] > kLargestSide || sizes[1] > kLargestSide ||
      (sizes.size() == 3 && sizes[2] > kMostFrames)) {
    return Error{fmt::format("{}: DimSize {} {}{} is beyond {} pixels a side or {} frames",
                             file.string(), sizes[0], sizes[1],
                             sizes.size() == 3 ? fmt::format(" {}", sizes[2]) : std::string(),
                             kLargestSide, kMostFrames)};
  }
  reader.width_ = static_cast<std::uint32_t>(sizes[0]);
  reader.height_ = static_cast<std::uint32_t>(sizes[1]);
  const std::size_t frame_count = sizes.size() == 3 ? static_cast<std::size_t>(sizes[2]) : 1;
  if (data_file_name.empty()) {
    reader.data_file_ = file;
    reader.data_offset_ = h.data_offset;
  } else {
    reader.data_file_ = file.parent_path() / data_file_name;
    reader.data_offset_ = 0;
    if (const std::string* skip = field("HeaderSize"); skip && !h.nrrd) {
      if (auto n = detail::parse_double(*skip); n && *n > 0) {
        reader.data_offset_ = static_cast<std::uint64_t>(*n);
      }
    }
    std::error_code ec;
    if (!std::filesystem::is_regular_file(reader.data_file_, ec)) {
      return Error{fmt::format("{}: its data file {} does not exist", file.string(),
                               reader.data_file_.string())};
    }
  }
  reader.frames_.resize(frame_count);
  for (auto& [index, fields] : h.frames) {
    if (index >= frame_count) {
      reader.warnings_.push_back(
          fmt::format("{}: header fields of frame {} ignored (the image holds {} frames)",
                      file.string(), index, frame_count));
      continue;
    }
    reader.frames_[index] = std::move(fields);
  }
  if (!reader.calibration_) {
    reader.warnings_.push_back(fmt::format(
        "{}: no calibration given (--calibration FILE.xml); ImageToProbe is taken as the "
        "header's pixel spacing {} × {} mm with no rotation",
        file.string(), reader.element_spacing_mm_[0], reader.element_spacing_mm_[1]));
  } else {
    reader.warnings_.insert(reader.warnings_.end(), reader.calibration_->warnings.begin(),
                            reader.calibration_->warnings.end());
    // Trackers are rigid, so the chain's shear is the calibration's.
    const double shear_deg =
        plus_frame_pose(glm::dmat4(1.0), reader.calibration_->image_to_probe_mm).shear_deg;
    if (std::abs(shear_deg) > 0.05) {
      reader.warnings_.push_back(fmt::format(
          "{}: the image axes of ImageToProbe are {:.2f}° from perpendicular; each scan's pose "
          "uses the nearest perpendicular pair (each axis turned by half of it)",
          reader.calibration_->file.string(), shear_deg));
    }
  }
  return reader;
}

Result<double> PlusSequenceReader::frame_timestamp_s(std::size_t i) const {
  const auto& fields = frames_.at(i);
  auto it = fields.find("Timestamp");
  if (it == fields.end()) {
    return Error{fmt::format("{}: frame {}: no Seq_Frame{:04}_Timestamp", file_.string(), i, i)};
  }
  auto value = detail::parse_double(it->second);
  if (!value) {
    return Error{fmt::format("{}: frame {}: Timestamp \"{}\" is not a number", file_.string(), i,
                             it->second)};
  }
  return *value;
}

Result<PlusFramePose> PlusSequenceReader::frame_pose(std::size_t i) const {
  const auto& fields = frames_.at(i);
  const std::string where = fmt::format("{}: frame {}", file_.string(), i);
  if (Status image = status_ok(fields, "ImageStatus", where); !image) return image.error();
  glm::dmat4 probe_to_reference(1.0);
  if (fields.count("ProbeToTrackerTransform") && fields.count("ReferenceToTrackerTransform")) {
    for (const char* name :
         {"ProbeToTrackerTransformStatus", "ReferenceToTrackerTransformStatus"}) {
      if (Status ok = status_ok(fields, name, where); !ok) return ok.error();
    }
    auto probe = transform_of(fields, "ProbeToTrackerTransform", where);
    if (!probe) return probe.error();
    auto reference = transform_of(fields, "ReferenceToTrackerTransform", where);
    if (!reference) return reference.error();
    if (std::abs(glm::determinant(reference.value())) < 1e-12) {
      return Error{fmt::format("{}: ReferenceToTrackerTransform is singular", where)};
    }
    probe_to_reference = glm::inverse(reference.value()) * probe.value();
  } else if (fields.count("ProbeToReferenceTransform")) {
    if (Status ok = status_ok(fields, "ProbeToReferenceTransformStatus", where); !ok) {
      return ok.error();
    }
    auto direct = transform_of(fields, "ProbeToReferenceTransform", where);
    if (!direct) return direct.error();
    probe_to_reference = direct.value();
  } else {
    return Error{
        fmt::format("{}: no ProbeToTrackerTransform with ReferenceToTrackerTransform, nor "
                    "ProbeToReferenceTransform",
                    where)};
  }
  glm::dmat4 image_to_probe(1.0);
  if (calibration_) {
    image_to_probe = calibration_->image_to_probe_mm;
  } else {
    image_to_probe[0][0] = element_spacing_mm_[0];
    image_to_probe[1][1] = element_spacing_mm_[1];
  }
  return plus_frame_pose(probe_to_reference, image_to_probe);
}

SurveyReadReport PlusSequenceReader::read(const std::function<void(Scan&&)>& on_scan,
                                          const std::function<void(std::size_t)>& on_progress,
                                          const ValidationLimits& limits) const {
  SurveyReadReport report;
  report.warnings = warnings_;
  const std::size_t frame_bytes =
      static_cast<std::size_t>(width_) * height_ * bytes_per_pixel(pixel_format_);
  FrameStream stream(data_file_, data_offset_, compressed_size_, compressed_);
  TimestampOrder order;

  // The valid extent: the clip rectangle within the image, narrowed to the fan's box.
  std::optional<PixelRect> extent;
  std::vector<std::uint8_t> fan_mask;
  if (calibration_ && calibration_->clip_rect) {
    const PixelRect& c = *calibration_->clip_rect;
    const std::uint32_t x0 = std::min(c.x, width_);
    const std::uint32_t y0 = std::min(c.y, height_);
    const std::uint32_t x1 = std::min(c.x + c.width, width_);
    const std::uint32_t y1 = std::min(c.y + c.height, height_);
    if (x1 > x0 && y1 > y0) extent = PixelRect{x0, y0, x1 - x0, y1 - y0};
    if (!extent || !(*extent == c)) {
      report.warnings.push_back(fmt::format(
          "{}: clip rectangle origin ({}, {}) size ({}, {}) reaches beyond the {} × {} image; "
          "clipped to it",
          calibration_->file.string(), c.x, c.y, c.width, c.height, width_, height_));
    }
  }
  if (calibration_ && calibration_->fan) {
    const PlusFan& fan = *calibration_->fan;
    fan_mask.assign(static_cast<std::size_t>(width_) * height_, 0);
    std::uint32_t min_x = width_, min_y = height_, max_x = 0, max_y = 0;
    for (std::uint32_t v = 0; v < height_; ++v) {
      for (std::uint32_t u = 0; u < width_; ++u) {
        if (!fan.contains(u, v)) continue;
        fan_mask[static_cast<std::size_t>(v) * width_ + u] = 1;
        min_x = std::min(min_x, u);
        min_y = std::min(min_y, v);
        max_x = std::max(max_x, u);
        max_y = std::max(max_y, v);
      }
    }
    PixelRect box = max_x >= min_x && max_y >= min_y
                        ? PixelRect{min_x, min_y, max_x - min_x + 1, max_y - min_y + 1}
                        : PixelRect{0, 0, 0, 0};
    if (extent) {
      const std::uint32_t x0 = std::max(box.x, extent->x);
      const std::uint32_t y0 = std::max(box.y, extent->y);
      const std::uint32_t x1 = std::min(box.x + box.width, extent->x + extent->width);
      const std::uint32_t y1 = std::min(box.y + box.height, extent->y + extent->height);
      box = x1 > x0 && y1 > y0 ? PixelRect{x0, y0, x1 - x0, y1 - y0} : PixelRect{0, 0, 0, 0};
    }
    if (box.width == 0) {
      report.warnings.push_back(fmt::format(
          "{}: the clipping fan covers no pixel of the {} × {} image; fan clipping not applied",
          calibration_->file.string(), width_, height_));
      fan_mask.clear();
    } else {
      extent = box;
    }
  }

  std::vector<std::uint8_t> frame(frame_bytes);
  for (std::size_t i = 0; i < frames_.size(); ++i) {
    if (Status got = stream.next(frame, i, frames_.size()); !got) {
      report.problems.push_back(got.error().message);
      report.skipped += frames_.size() - i;
      if (on_progress) on_progress(frames_.size());
      return report;
    }
    const std::string where = fmt::format("{}: frame {}", file_.string(), i);
    auto pose = frame_pose(i);
    auto timestamp = frame_timestamp_s(i);
    if (!pose || !timestamp) {
      report.problems.push_back(!pose ? pose.error().message : timestamp.error().message);
      ++report.skipped;
      if (on_progress) on_progress(i + 1);
      continue;
    }
    Scan scan;
    scan.sequence = i;
    scan.timestamp_s = timestamp.value();
    scan.pose = pose->pose;
    // Pixel index (u, v) lies at u·sx, v·sy on the plane (PLUS's image coordinates are pixel
    // centres); echoslice's pixel centres are half a pixel in from the origin.
    scan.geometry =
        CartesianGeometry{pose->spacing_m, {-0.5 * pose->spacing_m[0], -0.5 * pose->spacing_m[1]}};
    scan.pixel_format = pixel_format_;
    scan.width = width_;
    scan.height = height_;
    scan.pixels = frame;
    if (swap_bytes_ && bytes_per_pixel(pixel_format_) > 1) {
      swap_in_place(scan.pixels, bytes_per_pixel(pixel_format_));
    }
    if (!fan_mask.empty()) {
      const std::size_t bpp = bytes_per_pixel(pixel_format_);
      for (std::size_t p = 0; p < fan_mask.size(); ++p) {
        if (fan_mask[p] == 0) std::memset(scan.pixels.data() + p * bpp, 0, bpp);
      }
    }
    scan.valid_extent = extent;
    detail::admit_scan(std::move(scan), where, order, limits, report, on_scan);
    if (on_progress) on_progress(i + 1);
  }
  return report;
}

}  // namespace echoslice::io
