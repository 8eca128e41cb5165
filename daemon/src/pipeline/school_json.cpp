#include "echoslice/daemon/pipeline/school_json.hpp"

namespace echoslice::daemon {

namespace {

nlohmann::json vec3(const glm::dvec3& v) { return nlohmann::json::array({v.x, v.y, v.z}); }

}  // namespace

nlohmann::json school_json(const reconstruction::School& school,
                           const std::optional<io::DbScale>& db) {
  nlohmann::json j = {{"id", school.id},
                      {"open", school.open},
                      {"centroid_m", vec3(school.centroid_m)},
                      {"depth_m", school.depth_m()},
                      {"bounds_m", {vec3(school.bounds_min_m), vec3(school.bounds_max_m)}},
                      {"volume_m3", school.volume_m3},
                      {"mean_intensity", school.mean_intensity},
                      {"first_ping", school.first_ping},
                      {"last_ping", school.last_ping},
                      {"first_time_s", school.first_time_s},
                      {"last_time_s", school.last_time_s},
                      {"samples", school.samples}};
  const bool sv = db && db->quantity == io::DbQuantity::Sv;
  if (school.mean_db) j[sv ? "mean_sv_db" : "mean_db"] = *school.mean_db;
  if (sv && school.biomass_index) j["biomass_index"] = *school.biomass_index;
  return j;
}

nlohmann::json school_rule_json(const reconstruction::SchoolDetection& rule) {
  return {{"threshold", rule.threshold},
          {"min_samples", rule.min_samples},
          {"link_distance_m", rule.link_distance_m},
          {"close_after_pings", rule.close_after_pings},
          {"min_length_m", rule.min_length_m},
          {"min_height_m", rule.min_height_m},
          {"min_volume_m3", rule.min_volume_m3}};
}

}  // namespace echoslice::daemon
