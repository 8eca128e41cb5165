#pragma once
// The two synthetic scene models behind SyntheticSurvey, and what they share.

#include <cstdint>
#include <memory>
#include <vector>

#include <glm/vec3.hpp>

#include "echoslice/io/synthetic/synthetic_survey.hpp"

namespace echoslice::io::detail {

std::shared_ptr<const SyntheticScene> make_sonar_scene(const SyntheticOptions& options);
std::shared_ptr<const SyntheticScene> make_ultrasound_scene(const SyntheticOptions& options);

// Stores intensity (clamped to [0, 1]) as pixel `index` of `pixels` in `format`.
void store_intensity(std::vector<std::uint8_t>& pixels, std::size_t index, PixelFormat format,
                     double intensity);

// Position and heading of a platform along a planar track, integrated once at construction
// so that any scan can be made on its own.
struct TrackSample {
  glm::dvec3 position_m;  // x east, y north (sonar) / x, y on the phantom surface (ultrasound)
  double heading_rad;     // compass: 0 = +y, π/2 = +x
};

// Integrates a track of `count` samples `dt_s` apart at speed `speed_m_s`; the heading
// follows the track shape, `total_turn_rad` being the turn of Turn and Loop and the leg
// angle of Zigzag.
std::vector<TrackSample> integrate_track(SyntheticTrack track, std::uint32_t count, double dt_s,
                                         double speed_m_s, double initial_heading_rad,
                                         double total_turn_rad, std::uint32_t zigzag_leg);

}  // namespace echoslice::io::detail
