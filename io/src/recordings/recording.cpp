#include "echoslice/io/recordings/recording.hpp"

#include <variant>

#include <fmt/format.h>

#include "echoslice/io/recordings/kmall_reader.hpp"
#include "echoslice/io/recordings/plus_sequence.hpp"

namespace echoslice::io {

struct Recording::Source {
  std::variant<SurveyReader, PlusSequenceReader, KmallReader> reader;
  RecordingOptions options;
};

const char* to_string(RecordingFormat format) {
  switch (format) {
    case RecordingFormat::Survey:
      return "survey";
    case RecordingFormat::PlusSequence:
      return "plus-sequence";
    case RecordingFormat::Kmall:
      return "kmall";
  }
  return "unknown";
}

SurveyReadReport Recording::read(const std::function<void(Scan&&)>& on_scan,
                                 const std::function<void(std::size_t)>& on_progress,
                                 std::stop_token stop) const {
  ECHOSLICE_ASSERT(source_ != nullptr, "Recording::read on a moved-from recording");
  const RecordingOptions& options = source_->options;
  return std::visit(
      [&](const auto& reader) -> SurveyReadReport {
        using Reader = std::decay_t<decltype(reader)>;
        if constexpr (std::is_same_v<Reader, SurveyReader>) {
          return read_scans(reader, on_scan, on_progress, stop);
        } else if constexpr (std::is_same_v<Reader, PlusSequenceReader>) {
          return reader.read(on_scan, on_progress, options.limits, stop);
        } else {
          return reader.read(KmallOptions{options.db_range, options.sonar_pixel_format}, on_scan,
                             on_progress, options.limits, stop);
        }
      },
      source_->reader);
}

Result<Recording> open_recording(const std::filesystem::path& input,
                                 const RecordingOptions& options) {
  std::error_code ec;
  Recording recording;
  recording.path_ = input;
  auto source = std::make_shared<Recording::Source>();
  source->options = options;
  const std::string ext = input.extension().string();
  if (options.calibration && !(ext == ".mha" || ext == ".mhd" || ext == ".nrrd")) {
    return Error{
        fmt::format("{}: a calibration ({}) belongs to a PLUS sequence file (.mha, .mhd, .nrrd)",
                    input.string(), options.calibration->string())};
  }
  if (std::filesystem::is_regular_file(input, ec) &&
      !(ext == ".mha" || ext == ".mhd" || ext == ".nrrd" || ext == ".kmall" || ext == ".kmwcd")) {
    return Error{fmt::format(
        "{}: not a recording this build reads (accepted: a survey directory, .mha, .mhd, .nrrd "
        "PLUS sequences, .kmall or .kmwcd)",
        input.string())};
  }
  if (ext == ".mha" || ext == ".mhd" || ext == ".nrrd") {
    std::optional<PlusCalibration> calibration;
    if (options.calibration) {
      auto read = read_plus_calibration(*options.calibration);
      if (!read) return read.error();
      calibration = std::move(read.value());
    }
    auto reader = PlusSequenceReader::open(input, calibration);
    if (!reader) return reader.error();
    recording.format_ = RecordingFormat::PlusSequence;
    recording.scan_count_ = reader->frame_count();
    recording.manifest_.name = input.filename().string();
    recording.manifest_.description = "Tracked freehand ultrasound (PLUS sequence metafile)";
    recording.manifest_.source["generator"] = "echoslice convert";
    recording.manifest_.source["input"] = input.string();
    if (options.calibration)
      recording.manifest_.source["calibration"] = options.calibration->string();
    recording.manifest_.default_metadata = PlusSequenceReader::scan_metadata();
    source->reader = std::move(reader.value());
  } else if (ext == ".kmall" || ext == ".kmwcd") {
    auto reader = KmallReader::open(input);
    if (!reader) return reader.error();
    recording.format_ = RecordingFormat::Kmall;
    recording.scan_count_ = reader->pings().size();
    recording.manifest_.name = input.stem().string();
    recording.manifest_.description = "Kongsberg KMALL water column (#MWC), local east-north-up";
    recording.manifest_.source["generator"] = "echoslice convert";
    recording.manifest_.source["input"] = input.string();
    recording.manifest_.source["origin_latitude_deg"] =
        fmt::format("{:.9f}", reader->origin_latitude_deg());
    recording.manifest_.source["origin_longitude_deg"] =
        fmt::format("{:.9f}", reader->origin_longitude_deg());
    recording.manifest_.source["db_range"] =
        fmt::format("{},{}", options.db_range.min_db, options.db_range.max_db);
    recording.manifest_.default_metadata =
        kmall_scan_metadata(KmallOptions{options.db_range, options.sonar_pixel_format});
    source->reader = std::move(reader.value());
  } else {  // a survey directory; its reader says what is wrong with anything else
    auto reader = SurveyReader::open(input, options.limits);
    if (!reader) return reader.error();
    recording.format_ = RecordingFormat::Survey;
    recording.scan_count_ = reader->entries().size();
    recording.manifest_ = reader->manifest();
    source->reader = std::move(reader.value());
  }
  recording.source_ = std::move(source);
  return recording;
}

}  // namespace echoslice::io
