#pragma once
// Any recorded input, opened by what it is: a survey directory, a PLUS sequence metafile
// (.mha, .mhd, .nrrd; with an optional PLUS device-set XML), or a Kongsberg KMALL recording
// (.kmall with the .kmwcd beside it, or the .kmwcd).

#include <cstddef>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <stop_token>
#include <string>
#include <vector>

#include "echoslice/io/core/pixel_format.hpp"
#include "echoslice/io/core/result.hpp"
#include "echoslice/io/core/scan_validator.hpp"
#include "echoslice/io/recordings/sonar_amplitude.hpp"
#include "echoslice/io/survey/survey_manifest.hpp"
#include "echoslice/io/survey/survey_reader.hpp"

namespace echoslice::io {

enum class RecordingFormat { Survey, PlusSequence, Kmall };

const char* to_string(RecordingFormat format);  // "survey", "plus-sequence", "kmall"

struct RecordingOptions {
  std::optional<std::filesystem::path> calibration;  // PLUS device-set XML
  DbRange db_range;                                  // sonar amplitudes → intensities
  PixelFormat sonar_pixel_format = PixelFormat::U8;  // u8 or f32
  ValidationLimits limits;
};

class Recording {
 public:
  RecordingFormat format() const { return format_; }
  const std::filesystem::path& path() const { return path_; }
  // Scans the recording holds at most (for progress and the store's size).
  std::size_t scan_count() const { return scan_count_; }
  // name, description, provenance ([source]) and the scans' metadata for a survey written
  // from it.
  const SurveyManifest& manifest() const { return manifest_; }

  // Streams every scan: bad ones are reported, counted and skipped, like read_scans. `stop`
  // ends the pass before the next scan (a replay stopped mid-recording).
  SurveyReadReport read(const std::function<void(Scan&&)>& on_scan,
                        const std::function<void(std::size_t)>& on_progress = {},
                        std::stop_token stop = {}) const;

 private:
  friend Result<Recording> open_recording(const std::filesystem::path&, const RecordingOptions&);
  struct Source;
  RecordingFormat format_ = RecordingFormat::Survey;
  std::filesystem::path path_;
  std::size_t scan_count_ = 0;
  SurveyManifest manifest_;
  std::shared_ptr<const Source> source_;
};

// Opens `input` by what it is (a directory, or the file's extension). Fails when the input
// is unusable; problems with single scans are reported by read().
Result<Recording> open_recording(const std::filesystem::path& input,
                                 const RecordingOptions& options = {});

}  // namespace echoslice::io
