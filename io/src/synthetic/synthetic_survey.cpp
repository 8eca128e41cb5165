#include "echoslice/io/synthetic/synthetic_survey.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

#include <fmt/format.h>

#include "synthetic_scenes.hpp"

namespace echoslice::io {

std::optional<SyntheticKind> parse_synthetic_kind(std::string_view name) {
  if (name == "sonar") return SyntheticKind::Sonar;
  if (name == "ultrasound") return SyntheticKind::Ultrasound;
  return std::nullopt;
}

std::optional<SyntheticTrack> parse_synthetic_track(std::string_view name) {
  if (name == "straight") return SyntheticTrack::Straight;
  if (name == "turn") return SyntheticTrack::Turn;
  if (name == "zigzag") return SyntheticTrack::Zigzag;
  if (name == "loop") return SyntheticTrack::Loop;
  return std::nullopt;
}

const char* to_string(SyntheticKind kind) {
  return kind == SyntheticKind::Sonar ? "sonar" : "ultrasound";
}

const char* to_string(SyntheticTrack track) {
  switch (track) {
    case SyntheticTrack::Straight:
      return "straight";
    case SyntheticTrack::Turn:
      return "turn";
    case SyntheticTrack::Zigzag:
      return "zigzag";
    case SyntheticTrack::Loop:
      return "loop";
  }
  return "unknown";
}

const char* to_string(SyntheticRegion region) {
  switch (region) {
    case SyntheticRegion::None:
      return "none";
    case SyntheticRegion::School:
      return "school";
    case SyntheticRegion::Seabed:
      return "seabed";
    case SyntheticRegion::SubBottom:
      return "sub-bottom";
    case SyntheticRegion::Tissue:
      return "tissue";
    case SyntheticRegion::Anechoic:
      return "anechoic";
    case SyntheticRegion::Interface:
      return "interface";
  }
  return "unknown";
}

SyntheticSurvey::SyntheticSurvey(const SyntheticOptions& options) : options_(options) {
  ECHOSLICE_ASSERT(options.pings > 0, "a synthetic survey needs at least one ping");
  ECHOSLICE_ASSERT(is_supported(options.pixel_format), "unsupported pixel format");
  scene_ = options.kind == SyntheticKind::Sonar ? detail::make_sonar_scene(options_)
                                                : detail::make_ultrasound_scene(options_);
}

Scan SyntheticSurvey::scan(std::uint32_t index) const {
  ECHOSLICE_ASSERT(index < options_.pings, "scan index beyond the survey");
  return scene_->scan(index);
}

double SyntheticSurvey::density(const glm::dvec3& world_m, double time_s) const {
  return scene_->density(world_m, time_s);
}

SyntheticRegion SyntheticSurvey::region(const glm::dvec3& world_m, double time_s) const {
  return scene_->region(world_m, time_s);
}

std::string SyntheticSurvey::ground_truth_toml() const { return scene_->ground_truth_toml(); }

SurveyManifest SyntheticSurvey::manifest() const {
  SurveyManifest manifest;
  manifest.name = fmt::format("synthetic {} survey, {} track, seed {}", to_string(options_.kind),
                              to_string(options_.track), options_.seed);
  manifest.description = options_.kind == SyntheticKind::Sonar
                             ? "ME70-like downward fan over fish schools and a sea bottom"
                             : "freehand linear-probe sweep over a speckle phantom";
  manifest.default_geometry = scene_->geometry();
  manifest.source = {{"generator", "echoslice synth"},
                     {"kind", to_string(options_.kind)},
                     {"track", to_string(options_.track)},
                     {"seed", fmt::format("{}", options_.seed)},
                     {"pings", fmt::format("{}", options_.pings)},
                     {"stabilised", options_.stabilised ? "true" : "false"}};
  return manifest;
}

namespace detail {

void store_intensity(std::vector<std::uint8_t>& pixels, std::size_t index, PixelFormat format,
                     double intensity) {
  const double clamped = std::clamp(intensity, 0.0, 1.0);
  switch (format) {
    case PixelFormat::U8:
      pixels[index] = static_cast<std::uint8_t>(std::lround(clamped * 255.0));
      return;
    case PixelFormat::U16: {
      const auto value = static_cast<std::uint16_t>(std::lround(clamped * 65535.0));
      std::memcpy(pixels.data() + 2 * index, &value, 2);
      return;
    }
    case PixelFormat::F32: {
      const auto value = static_cast<float>(clamped);
      std::memcpy(pixels.data() + 4 * index, &value, 4);
      return;
    }
  }
}

std::vector<TrackSample> integrate_track(SyntheticTrack track, std::uint32_t count, double dt_s,
                                         double speed_m_s, double initial_heading_rad,
                                         double total_turn_rad, std::uint32_t zigzag_leg) {
  constexpr int kSubsteps = 16;
  const double duration_s = std::max(1.0, static_cast<double>(count - 1)) * dt_s;
  const double turn_rate = total_turn_rad / duration_s;
  // Zigzag turns between legs take 40 % of a leg.
  const double max_turn_rate = std::abs(total_turn_rad) / (0.4 * std::max(1u, zigzag_leg) * dt_s);
  std::vector<TrackSample> samples;
  samples.reserve(count);
  glm::dvec3 position(0.0);
  double heading = initial_heading_rad;
  for (std::uint32_t i = 0; i < count; ++i) {
    samples.push_back({position, heading});
    for (int step = 0; step < kSubsteps; ++step) {
      const double h = dt_s / kSubsteps;
      const double t = (i + (step + 0.5) / kSubsteps) * dt_s;
      switch (track) {
        case SyntheticTrack::Straight:
          break;
        case SyntheticTrack::Turn:
        case SyntheticTrack::Loop:
          heading += turn_rate * h;
          break;
        case SyntheticTrack::Zigzag: {
          const auto leg = static_cast<std::uint32_t>(t / dt_s) / std::max(1u, zigzag_leg);
          const double target =
              initial_heading_rad + ((leg % 2 == 0) ? 0.5 : -0.5) * total_turn_rad;
          heading += std::clamp(target - heading, -max_turn_rate * h, max_turn_rate * h);
          break;
        }
      }
      position += h * speed_m_s * glm::dvec3(std::sin(heading), std::cos(heading), 0.0);
    }
  }
  return samples;
}

}  // namespace detail
}  // namespace echoslice::io
