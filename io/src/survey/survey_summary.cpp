#include "echoslice/io/survey/survey_summary.hpp"

#include <cmath>

#include <fmt/format.h>
#include <glm/geometric.hpp>

namespace echoslice::io {

void SurveySummary::add(const Scan& scan) {
  if (scan_count_ == 0) {
    first_timestamp_s_ = scan.timestamp_s;
    first_sequence_ = scan.sequence;
  }
  last_timestamp_s_ = scan.timestamp_s;
  last_sequence_ = scan.sequence;
  ++scan_count_;
  const glm::dvec3 origin(scan.pose[3]);
  if (last_origin_) track_length_m_ += glm::distance(*last_origin_, origin);
  last_origin_ = origin;
  ++image_sizes_[{scan.width, scan.height}];
  ++pixel_formats_[scan.pixel_format];
  ++geometries_[describe_geometry(scan.geometry, scan.width, scan.height)];
  ++metadata_[describe_metadata(scan.metadata)];
  if (!scan.bottom_range_m.empty()) {
    ++scans_with_bottom_;
    bottom_beams_ += scan.bottom_range_m.size();
    for (const float range : scan.bottom_range_m) bottom_detections_ += !std::isnan(range);
  }
  bounds_.extend(io::world_bounds(scan));
}

double SurveySummary::mean_rate_hz() const {
  const double span = time_span_s();
  return scan_count_ >= 2 && span > 0.0 ? static_cast<double>(scan_count_ - 1) / span : 0.0;
}

double SurveySummary::mean_speed_m_s() const {
  const double span = time_span_s();
  return span > 0.0 ? track_length_m_ / span : 0.0;
}

std::string describe_metadata(const ScanMetadata& metadata) {
  const std::string modality = metadata.modality == Modality::Unknown
                                   ? "unknown modality (the stream does not say)"
                                   : to_string(metadata.modality);
  if (!metadata.db) return modality + ", intensity without a unit";
  return fmt::format("{}, {} in dB: intensity 0 to 1 is {:g} to {:g} dB", modality,
                     to_string(metadata.db->quantity), metadata.db->at_zero_db,
                     metadata.db->at_one_db);
}

std::string describe_geometry(const ScanGeometry& geometry, std::uint32_t width,
                              std::uint32_t height) {
  if (const auto* g = std::get_if<CartesianGeometry>(&geometry)) {
    return fmt::format(
        "cartesian: {:g} × {:g} mm pixels, origin ({:g}, {:g}) m, image "
        "{:g} × {:g} mm",
        g->spacing_m[0] * 1e3, g->spacing_m[1] * 1e3, g->origin_m[0], g->origin_m[1],
        width * g->spacing_m[0] * 1e3, height * g->spacing_m[1] * 1e3);
  }
  const auto& g = std::get<FanGeometry>(geometry);
  const auto edges = fan_edge_angles_deg(g);
  return fmt::format("fan: {} {}beams over {:g}° to {:g}°, range {:g} to {:g} m in {} samples",
                     width, g.beam_angles_deg.empty() ? "uniform " : "listed ", edges[0], edges[1],
                     g.range_start_m, g.range_stop_m, height);
}

}  // namespace echoslice::io
