// The PLUS sequence reader: checks the header's image fields, then streams the frames (raw or
// inflated), byte-swapped and fan-clipped as needed, each posed and validated.

#include "echoslice/io/recordings/plus_sequence.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <fstream>

#include <fmt/format.h>
#include <zlib.h>

#include "echoslice/io/core/timestamp_order.hpp"
#include "plus_header.hpp"
#include "recording_support.hpp"

namespace echoslice::io {

namespace {

// Byte counts in the header are read as numbers; one beyond what a double holds exactly is
// refused, not converted (found by fuzz_plus_sequence: a CompressedDataSize of 3.8e133).
constexpr double kLargestByteCount = 9007199254740992.0;  // 2^53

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

Result<PlusSequenceReader> PlusSequenceReader::open(const std::filesystem::path& file,
                                                    std::optional<PlusCalibration> calibration) {
  auto header = detail::read_header(file);
  if (!header) return header.error();
  detail::PlusHeader& h = header.value();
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
    if (!type || !detail::nrrd_type(*type)) {
      return Error{fmt::format("{}: NRRD type is \"{}\" (accepted: uchar, ushort, float)",
                               file.string(), type ? *type : "")};
    }
    reader.pixel_format_ = *detail::nrrd_type(*type);
    const std::string* size_field = field("sizes");
    auto parsed = size_field ? detail::numbers(*size_field) : std::nullopt;
    if (!parsed) return Error{fmt::format("{}: NRRD has no usable `sizes` field", file.string())};
    sizes = *parsed;
    const std::string encoding = field("encoding") ? detail::lower(*field("encoding")) : "raw";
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
      if (auto s = detail::numbers(*spacings); s && s->size() >= 2) {
        reader.element_spacing_mm_ = {(*s)[0], (*s)[1]};
      }
    }
    if (const std::string* detached = field("data file") ? field("data file") : field("datafile")) {
      data_file_name = *detached;
    }
  } else {
    const std::string* type = field("ElementType");
    if (!type || !detail::metaimage_type(*type)) {
      return Error{
          fmt::format("{}: ElementType is \"{}\" (accepted: MET_UCHAR, MET_USHORT, MET_FLOAT)",
                      file.string(), type ? *type : "")};
    }
    reader.pixel_format_ = *detail::metaimage_type(*type);
    if (const std::string* channels = field("ElementNumberOfChannels");
        channels && *channels != "1") {
      return Error{fmt::format("{}: ElementNumberOfChannels is {} (only 1 is accepted)",
                               file.string(), *channels)};
    }
    const std::string* dims = field("DimSize");
    auto parsed = dims ? detail::numbers(*dims) : std::nullopt;
    if (!parsed) return Error{fmt::format("{}: no usable DimSize", file.string())};
    sizes = *parsed;
    const std::string* compressed = field("CompressedData");
    reader.compressed_ = compressed && detail::lower(*compressed) == "true";
    if (const std::string* csize = field("CompressedDataSize"); reader.compressed_ && csize) {
      auto n = detail::parse_double(*csize);
      if (n && *n > kLargestByteCount) {
        return Error{fmt::format("{}: CompressedDataSize {} is beyond {} bytes", file.string(), *n,
                                 kLargestByteCount)};
      }
      if (n && *n > 0) reader.compressed_size_ = static_cast<std::uint64_t>(*n);
    }
    const std::string* msb = field("BinaryDataByteOrderMSB");
    if (!msb) msb = field("ElementByteOrderMSB");
    if (msb) {
      reader.swap_bytes_ =
          (detail::lower(*msb) == "true") != (std::endian::native == std::endian::big);
    }
    if (const std::string* spacing = field("ElementSpacing")) {
      if (auto s = detail::numbers(*spacing); s && s->size() >= 2) {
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
      auto n = detail::parse_double(*skip);
      if (n && *n > kLargestByteCount) {
        return Error{fmt::format("{}: HeaderSize {} is beyond {} bytes", file.string(), *n,
                                 kLargestByteCount)};
      }
      if (n && *n > 0) reader.data_offset_ = static_cast<std::uint64_t>(*n);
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

SurveyReadReport PlusSequenceReader::read(const std::function<void(Scan&&)>& on_scan,
                                          const std::function<void(std::size_t)>& on_progress,
                                          const ValidationLimits& limits,
                                          std::stop_token stop) const {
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
    if (stop.stop_requested()) break;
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
    scan.metadata = scan_metadata();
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
