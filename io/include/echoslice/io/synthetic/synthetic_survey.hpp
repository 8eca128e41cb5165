#pragma once
// Synthetic surveys: the built-in default for demos and tests. A sonar survey is a vessel
// with an ME70-like downward fan passing over fish schools above a sea bottom; an
// ultrasound survey is a freehand sweep over a phantom. Everything is a function of the
// options and the seed: scan i is the same whichever order scans are made in.

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include <glm/vec3.hpp>

#include "echoslice/io/core/scan.hpp"
#include "echoslice/io/survey/survey_manifest.hpp"

namespace echoslice::io {

enum class SyntheticKind { Sonar, Ultrasound };

// Synthetic sonar intensities are Sv-like (volume backscattering strength, dB re 1 m⁻¹),
// linear in dB: intensity 0 ↔ kSyntheticSonarDbAtZero, 1 ↔ kSyntheticSonarDbAtOne. The noise
// (about −75 dB) stays above 0 and the seabed (−20 to −10 dB) below 1 after u8 quantisation.
inline constexpr double kSyntheticSonarDbAtZero = -90.0;
inline constexpr double kSyntheticSonarDbAtOne = 0.0;
// Synthetic ultrasound intensities are log-compressed echo amplitude over this dynamic range,
// 0 dB being the brightest reflector: intensity = 1 + dB / range.
inline constexpr double kSyntheticUltrasoundDynamicRangeDb = 60.0;

// What a world point of a synthetic scene is (SyntheticSurvey::region), for test masks.
enum class SyntheticRegion : std::uint8_t {
  None,       // sonar: open water (noise, plankton); ultrasound: air above the phantom
  School,     // sonar: inside a fish school's ellipsoid
  Seabed,     // sonar: the bottom echo, from the bottom surface to seabed_layer_m below it
  SubBottom,  // sonar: deeper, where the bottom echo has faded
  Tissue,     // ultrasound: speckle of the gel and of the echogenic sphere's inside
  Anechoic,   // ultrasound: inside the cyst and the vessel's lumen
  Interface,  // ultrasound: a specular surface: an object's boundary, the vessel wall, a wire
};
const char* to_string(SyntheticRegion region);
enum class SyntheticTrack { Straight, Turn, Zigzag, Loop };

std::optional<SyntheticKind> parse_synthetic_kind(std::string_view name);
std::optional<SyntheticTrack> parse_synthetic_track(std::string_view name);
const char* to_string(SyntheticKind kind);
const char* to_string(SyntheticTrack track);

struct SyntheticOptions {
  SyntheticKind kind = SyntheticKind::Sonar;
  std::uint32_t pings = 64;
  SyntheticTrack track = SyntheticTrack::Straight;
  std::uint64_t seed = 1;
  std::uint32_t width = 0;   // 0: the kind's default (sonar 45 beams; ultrasound 128)
  std::uint32_t height = 0;  // 0: the kind's default (sonar 256 samples; ultrasound 160)
  PixelFormat pixel_format = PixelFormat::U8;
  // Sonar: beams stabilised electronically against roll and pitch, as the ME70's are, so
  // the fan stays vertical and athwartships (heave and heading still move it).
  bool stabilised = false;
};

// Internal scene model of one kind (src/synthetic_*.cpp).
class SyntheticScene {
 public:
  virtual ~SyntheticScene() = default;
  virtual Scan scan(std::uint32_t index) const = 0;
  virtual double density(const glm::dvec3& world_m, double time_s) const = 0;
  virtual SyntheticRegion region(const glm::dvec3& world_m, double time_s) const = 0;
  virtual ScanGeometry geometry() const = 0;
  virtual std::string ground_truth_toml() const = 0;
};

class SyntheticSurvey {
 public:
  explicit SyntheticSurvey(const SyntheticOptions& options);

  const SyntheticOptions& options() const { return options_; }
  std::uint32_t size() const { return options_.pings; }
  Scan scan(std::uint32_t index) const;

  // Ground truth: the scene's echo density in [0, 1] at a world point and time — the
  // intensity a scan shows there before speckle, noise and quantisation (sonar: schools and
  // bottom only, on the kSyntheticSonarDb scale; ultrasound: the phantom's mean echo level).
  double density(const glm::dvec3& world_m, double time_s) const;
  // Ground truth: which part of the scene a world point is in at a time.
  SyntheticRegion region(const glm::dvec3& world_m, double time_s) const;
  // The analytic description of the scene (schools, bottom, phantom objects) as TOML.
  std::string ground_truth_toml() const;
  SurveyManifest manifest() const;

 private:
  SyntheticOptions options_;
  std::shared_ptr<const SyntheticScene> scene_;
};

}  // namespace echoslice::io
