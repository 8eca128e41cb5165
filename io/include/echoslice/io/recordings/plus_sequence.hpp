#pragma once
// PLUS toolkit sequence metafiles: tracked freehand ultrasound frames in one file, as
// MetaImage (.mha with the data inside, .mhd beside a data file) or NRRD (.nrrd, fields as
// `key:=value`), raw or zlib/gzip-compressed (docs/formats.md, "PLUS sequence metafiles").

#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <stop_token>
#include <string>
#include <vector>

#include <glm/mat4x4.hpp>

#include "echoslice/io/core/pixel_format.hpp"
#include "echoslice/io/core/result.hpp"
#include "echoslice/io/core/scan_metadata.hpp"
#include "echoslice/io/core/scan_validator.hpp"
#include "echoslice/io/recordings/plus_calibration.hpp"
#include "echoslice/io/survey/survey_reader.hpp"

namespace echoslice::io {

// How a frame's image plane lies in the reference frame.
struct PlusFramePose {
  // ImageToReference = inverse(ReferenceToTracker) · ProbeToTracker · ImageToProbe:
  // image pixels → reference millimetres, as PLUS defines it.
  glm::dmat4 image_to_reference_mm{1.0};
  glm::dmat4 pose{1.0};                       // image-plane metres → reference metres (rigid)
  std::array<double, 2> spacing_m{1.0, 1.0};  // lengths of the first two columns, in metres
  double shear_deg = 0.0;                     // how far the image axes are from perpendicular
};

// Splits ImageToReference = probe_to_reference · image_to_probe (millimetres) into a rigid pose
// in metres and the pixel spacing (the lengths of image_to_probe's first two columns). The two
// image axes are made perpendicular symmetrically (each turned by half the shear); the third
// axis keeps the handedness of ImageToReference's third column.
PlusFramePose plus_frame_pose(const glm::dmat4& probe_to_reference_mm,
                              const glm::dmat4& image_to_probe_mm);

class PlusSequenceReader {
 public:
  // What every scan of a sequence is: ultrasound; its intensities are not dB.
  static ScanMetadata scan_metadata() { return {Modality::Ultrasound, std::nullopt}; }

  // Reads the header (not the pixels). Without a calibration, ImageToProbe is the header's
  // ElementSpacing (millimetres per pixel) and a warning says so.
  static Result<PlusSequenceReader> open(const std::filesystem::path& file,
                                         std::optional<PlusCalibration> calibration = {});

  const std::filesystem::path& file() const { return file_; }
  std::size_t frame_count() const { return frames_.size(); }
  std::uint32_t width() const { return width_; }
  std::uint32_t height() const { return height_; }
  PixelFormat pixel_format() const { return pixel_format_; }
  const std::vector<std::string>& warnings() const { return warnings_; }
  // Header fields of frame i without their Seq_FrameNNNN_ prefix ("Timestamp", ...).
  const std::map<std::string, std::string>& frame_fields(std::size_t i) const {
    return frames_.at(i);
  }

  // The frame's pose, or why it is skipped (INVALID status, missing transform or timestamp).
  Result<PlusFramePose> frame_pose(std::size_t i) const;
  Result<double> frame_timestamp_s(std::size_t i) const;

  // Streams the frames in order through validation and the TimestampOrder policy. Frames with
  // an INVALID transform or image status are skipped and counted; a file that ends early is
  // one problem naming the byte offset and the frame, and the frames before it are delivered.
  // `stop` ends the pass before the next frame.
  SurveyReadReport read(const std::function<void(Scan&&)>& on_scan,
                        const std::function<void(std::size_t)>& on_progress = {},
                        const ValidationLimits& limits = {}, std::stop_token stop = {}) const;

 private:
  std::filesystem::path file_;
  std::filesystem::path data_file_;
  std::uint64_t data_offset_ = 0;
  std::optional<std::uint64_t> compressed_size_;
  bool compressed_ = false;
  bool swap_bytes_ = false;
  std::uint32_t width_ = 0;
  std::uint32_t height_ = 0;
  PixelFormat pixel_format_ = PixelFormat::U8;
  std::array<double, 2> element_spacing_mm_{1.0, 1.0};
  std::optional<PlusCalibration> calibration_;
  std::vector<std::map<std::string, std::string>> frames_;
  std::vector<std::string> warnings_;
};

}  // namespace echoslice::io
