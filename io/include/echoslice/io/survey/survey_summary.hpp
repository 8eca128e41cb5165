#pragma once
// What `echoslice info` reports about a stream of scans, accumulated one scan at a time.

#include <cstddef>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <utility>

#include <glm/vec3.hpp>

#include "echoslice/io/core/scan.hpp"
#include "echoslice/io/core/scan_bounds.hpp"

namespace echoslice::io {

class SurveySummary {
 public:
  void add(const Scan& scan);

  std::size_t scan_count() const { return scan_count_; }
  double first_timestamp_s() const { return first_timestamp_s_; }
  double last_timestamp_s() const { return last_timestamp_s_; }
  std::uint64_t first_sequence() const { return first_sequence_; }
  std::uint64_t last_sequence() const { return last_sequence_; }
  double time_span_s() const { return scan_count_ ? last_timestamp_s_ - first_timestamp_s_ : 0.0; }
  // Scans per second over the span: (n − 1) / span; 0 with fewer than two scans.
  double mean_rate_hz() const;
  // Length of the path of the image-plane origins, and the mean speed along it.
  double track_length_m() const { return track_length_m_; }
  double mean_speed_m_s() const;

  const std::map<std::pair<std::uint32_t, std::uint32_t>, std::size_t>& image_sizes() const {
    return image_sizes_;
  }
  const std::map<PixelFormat, std::size_t>& pixel_formats() const { return pixel_formats_; }
  // Geometry descriptions ("fan: 45 beams from -70° to 70°, range 0 to 100 m") and counts.
  const std::map<std::string, std::size_t>& geometries() const { return geometries_; }
  // What the scans say they are (describe_metadata) and counts.
  const std::map<std::string, std::size_t>& metadata() const { return metadata_; }
  // The sounder's bottom (Scan::bottom_range_m): scans that carry one, and of their beams
  // those with a detection.
  std::size_t scans_with_bottom() const { return scans_with_bottom_; }
  std::size_t bottom_beams() const { return bottom_beams_; }
  std::size_t bottom_detections() const { return bottom_detections_; }
  const Aabb& world_bounds() const { return bounds_; }

 private:
  std::size_t scan_count_ = 0;
  double first_timestamp_s_ = 0.0;
  double last_timestamp_s_ = 0.0;
  std::uint64_t first_sequence_ = 0;
  std::uint64_t last_sequence_ = 0;
  double track_length_m_ = 0.0;
  std::optional<glm::dvec3> last_origin_;
  std::map<std::pair<std::uint32_t, std::uint32_t>, std::size_t> image_sizes_;
  std::map<PixelFormat, std::size_t> pixel_formats_;
  std::map<std::string, std::size_t> geometries_;
  std::map<std::string, std::size_t> metadata_;
  std::size_t scans_with_bottom_ = 0;
  std::size_t bottom_beams_ = 0;
  std::size_t bottom_detections_ = 0;
  Aabb bounds_;
};

// "sonar, Sv in dB: intensity 0 to 1 is -90 to 0 dB", "ultrasound, intensity without a
// unit", "unknown modality (the stream does not say), …".
std::string describe_metadata(const ScanMetadata& metadata);

// One line describing a geometry for an image `width` columns wide.
std::string describe_geometry(const ScanGeometry& geometry, std::uint32_t width,
                              std::uint32_t height);

}  // namespace echoslice::io
