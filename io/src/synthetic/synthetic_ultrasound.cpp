// Synthetic tracked freehand ultrasound: a linear probe (default 128 × 160 pixels of
// 0.3 mm) swept by hand at 8–15 mm/s and 25–35 frames/s over a gel phantom holding a
// bright sphere, an anechoic cyst, a vessel with a bright wall and three thin wires. Echo
// levels are in dB re the brightest reflector, log-compressed over
// kSyntheticUltrasoundDynamicRangeDb as a B-mode display shows them: tissue is Rayleigh speckle
// around −42 dB (intensity 0.1–0.35), objects' surfaces are specular, −10 to 0 dB (0.8–1.0).

#include <algorithm>
#include <cmath>
#include <numbers>
#include <optional>

#include <fmt/format.h>
#include <glm/geometric.hpp>
#include <glm/mat4x4.hpp>

#include "synthetic_random.hpp"
#include "synthetic_scenes.hpp"

namespace echoslice::io::detail {

namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kDeg = kPi / 180.0;
constexpr double kStartTime_s = 1000.0;  // tracker clocks count from their own start
constexpr double kPixel_m = 0.3e-3;
constexpr double kTissue_dB = -42.0;  // the gel's mean level
constexpr double kNoise_dB = -62.0;   // electronic noise, below the displayed range
// A surface seen side-on (normal across the beam) echoes this much less than head-on; the
// beam is taken as vertical (the hand tilts it by 2° at most).
constexpr double kObliqueLoss_dB = 4.0;
// A specular echo is Rician: a steady reflection plus this much diffuse amplitude.
constexpr double kSpecularSpread = 0.15;

enum class Shape { Sphere, CylinderY };
enum class Inside { Tissue, Anechoic, Reflector };

struct PhantomObject {
  const char* name;
  Shape shape;
  glm::dvec3 centre_m;
  double radius_m;
  Inside inside;
  double inside_db;   // Tissue: mean level; Reflector: specular level; Anechoic: unused
  double surface_m;   // thickness of the specular surface outside radius_m, 0: none
  double surface_db;  // its level head-on
};

// The mean echo at a point: what it is and its level in dB (none: no echo but noise).
struct Echo {
  SyntheticRegion region = SyntheticRegion::None;
  std::optional<double> level_db;
  bool specular = false;
};

double linear(double db) { return std::pow(10.0, db / 10.0); }

// Depth attenuation that the scanner's time-gain compensation leaves (0 to −3 dB).
double attenuation_db(double depth_m) {
  return 20.0 * std::log10(0.6 + 0.4 * std::exp(-std::max(0.0, depth_m) / 0.04));
}

double intensity_of_db(double db) { return 1.0 + db / kSyntheticUltrasoundDynamicRangeDb; }

class UltrasoundScene final : public SyntheticScene {
 public:
  explicit UltrasoundScene(const SyntheticOptions& options) : options_(options) {
    width_ = options.width ? options.width : 128;
    height_ = options.height ? options.height : 160;
    RandomStream random(hash_indices(options.seed, 0x0157));
    frame_rate_hz_ = random.uniform(25.0, 35.0);
    speed_m_s_ = random.uniform(8e-3, 15e-3);
    for (double& phase : tremor_phase_) phase = random.uniform(0.0, 2 * kPi);
    const double dt = 1.0 / frame_rate_hz_;
    const double turn = [&] {
      switch (options.track) {
        case SyntheticTrack::Straight:
          return 0.0;
        case SyntheticTrack::Turn:
          return random.sign() * kPi / 3;
        case SyntheticTrack::Zigzag:
          return 50.0 * kDeg;
        case SyntheticTrack::Loop:
          return random.sign() * 2 * kPi;
      }
      return 0.0;
    }();
    track_ = integrate_track(options.track, options.pings, dt, speed_m_s_, 0.0, turn,
                             std::max(8u, options.pings / 4));
    glm::dvec3 low(1e9), high(-1e9);
    for (const TrackSample& s : track_) {
      low = glm::min(low, s.position_m);
      high = glm::max(high, s.position_m);
    }
    const glm::dvec3 mid = 0.5 * (low + high);
    const double length = std::max(6e-3, high.y - low.y);
    auto jitter = [&](double amount) { return random.uniform(-amount, amount); };
    const double sphere_radius = std::min(5e-3, 0.45 * length + 1e-3);
    const double cyst_radius = std::min(4e-3, 0.4 * length + 1e-3);
    const double wire_radius = 0.5e-3;
    // A specular surface as thick as the axial resolution (two pixels).
    const double surface = 2 * kPixel_m;
    objects_ = {
        {"sphere",
         Shape::Sphere,
         {mid.x + 6e-3 + jitter(2e-3), mid.y + jitter(0.1 * length), -20e-3 + jitter(3e-3)},
         sphere_radius,
         Inside::Tissue,
         -36.0,
         surface,
         -3.0},
        {"cyst",
         Shape::Sphere,
         {mid.x - 8e-3 + jitter(2e-3), mid.y + jitter(0.1 * length), -30e-3 + jitter(3e-3)},
         cyst_radius,
         Inside::Anechoic,
         0.0,
         surface,
         -5.0},
        {"vessel",
         Shape::CylinderY,
         {mid.x - 2e-3 + jitter(2e-3), 0.0, -12e-3 + jitter(2e-3)},
         2.2e-3,
         Inside::Anechoic,
         0.0,
         0.7e-3,
         -2.0},
        {"wire_left",
         Shape::CylinderY,
         {mid.x - 10e-3, 0.0, -38e-3},
         wire_radius,
         Inside::Reflector,
         0.0,
         0.0,
         0.0},
        {"wire_centre",
         Shape::CylinderY,
         {mid.x, 0.0, -40e-3},
         wire_radius,
         Inside::Reflector,
         0.0,
         0.0,
         0.0},
        {"wire_right",
         Shape::CylinderY,
         {mid.x + 10e-3, 0.0, -42e-3},
         wire_radius,
         Inside::Reflector,
         0.0,
         0.0,
         0.0},
    };
  }

  ScanGeometry geometry() const override {
    CartesianGeometry g;
    g.spacing_m = {kPixel_m, kPixel_m};
    g.origin_m = {-0.5 * width_ * kPixel_m, 0.0};
    return g;
  }

  double density(const glm::dvec3& p, double /*time_s*/) const override {
    const Echo e = echo(p);
    if (!e.level_db) return 0.0;
    return std::clamp(intensity_of_db(*e.level_db + attenuation_db(-p.z)), 0.0, 1.0);
  }

  SyntheticRegion region(const glm::dvec3& p, double /*time_s*/) const override {
    return echo(p).region;
  }

  Scan scan(std::uint32_t index) const override {
    Scan scan;
    scan.metadata.modality = Modality::Ultrasound;  // B-mode grey levels, no calibrated dB
    scan.sequence = index;
    const double dt = 1.0 / frame_rate_hz_;
    RandomStream jitter(hash_indices(options_.seed, 0x7197, index));
    scan.timestamp_s = kStartTime_s + index * dt + jitter.uniform(-0.002, 0.002);
    scan.pose = pose(track_[index], scan.timestamp_s - kStartTime_s);
    scan.geometry = geometry();
    scan.pixel_format = options_.pixel_format;
    scan.width = width_;
    scan.height = height_;
    scan.pixels.resize(static_cast<std::size_t>(width_) * height_ *
                       bytes_per_pixel(options_.pixel_format));
    for (std::uint32_t v = 0; v < height_; ++v) {
      for (std::uint32_t u = 0; u < width_; ++u) {
        const glm::dvec2 q = pixel_centre_on_plane(scan.geometry, width_, height_, u, v);
        const glm::dvec3 p(scan.pose * glm::dvec4(q, 0.0, 1.0));
        const double intensity = echo_intensity(p, index, u, v);
        store_intensity(scan.pixels, static_cast<std::size_t>(v) * width_ + u,
                        options_.pixel_format, intensity);
      }
    }
    return scan;
  }

  std::string ground_truth_toml() const override {
    std::string out = fmt::format(
        "# Ground truth of a synthetic freehand ultrasound sweep (echoslice synth, seed {}).\n"
        "# World: x, y on the phantom surface (z = 0), z up, metres. Levels in dB re the\n"
        "# brightest reflector: gel tissue_db inside the phantom (z < 0), nothing above;\n"
        "# objects override it in order. An object's inside is tissue (Rayleigh speckle around\n"
        "# inside_db), anechoic (noise only) or a reflector (specular, inside_db); a surface of\n"
        "# surface_m outside radius_m is specular at surface_db − oblique_loss_db·(1 − |n_z|).\n"
        "# Depth adds 20·log10(0.6 + 0.4·exp(−depth/0.04 m)); noise_db is added as power.\n"
        "# intensity = 1 + dB / dynamic_range_db, clamped to [0, 1]; density(p, t) is that of\n"
        "# the mean level, before speckle and noise.\n"
        "kind = \"ultrasound\"\nseed = {}\nframe_rate_hz = {}\nspeed_m_per_s = {}\n"
        "start_time_s = {}\ndynamic_range_db = {}\ntissue_db = {}\nnoise_db = {}\n"
        "oblique_loss_db = {}\nspecular_spread = {}\n",
        options_.seed, options_.seed, frame_rate_hz_, speed_m_s_, kStartTime_s,
        kSyntheticUltrasoundDynamicRangeDb, kTissue_dB, kNoise_dB, kObliqueLoss_dB,
        kSpecularSpread);
    for (const PhantomObject& o : objects_) {
      const char* inside = o.inside == Inside::Tissue     ? "tissue"
                           : o.inside == Inside::Anechoic ? "anechoic"
                                                          : "reflector";
      out += fmt::format(
          "\n[[object]]\nname = \"{}\"\nshape = \"{}\"\ncentre_m = [{}, {}, {}]\nradius_m = {}\n"
          "inside = \"{}\"\ninside_db = {}\nsurface_m = {}\nsurface_db = {}\n",
          o.name, o.shape == Shape::Sphere ? "sphere" : "cylinder along y", o.centre_m.x,
          o.centre_m.y, o.centre_m.z, o.radius_m, inside, o.inside_db, o.surface_m, o.surface_db);
    }
    return out;
  }

 private:
  // Plane x → across the probe face, plane y → into the phantom, normal → the sweep
  // direction; a hand adds tilt, rock, lateral wobble and pressure changes.
  glm::dmat4 pose(const TrackSample& at, double t) const {
    const double tilt = 2.0 * kDeg * std::sin(2 * kPi * t / 1.7 + tremor_phase_[0]);
    const double rock = 1.5 * kDeg * std::sin(2 * kPi * t / 2.3 + tremor_phase_[1]);
    const double lateral = 0.5e-3 * std::sin(2 * kPi * t / 1.1 + tremor_phase_[2]);
    const double press = 0.15e-3 * (1.0 + std::sin(2 * kPi * t / 0.9 + tremor_phase_[3]));
    const double h = at.heading_rad;
    const glm::dvec3 forward(std::sin(h), std::cos(h), 0.0);
    const glm::dvec3 right(std::cos(h), -std::sin(h), 0.0);
    const glm::dvec3 down(0.0, 0.0, -1.0);
    // Tilt turns the image plane about the probe's face line, rock about the beam axis.
    const glm::dvec3 n1 = forward * std::cos(tilt) + down * std::sin(tilt);
    const glm::dvec3 d1 = down * std::cos(tilt) - forward * std::sin(tilt);
    const glm::dvec3 x = right * std::cos(rock) + n1 * std::sin(rock);
    const glm::dvec3 n = n1 * std::cos(rock) - right * std::sin(rock);
    glm::dmat4 m(1.0);
    m[0] = glm::dvec4(x, 0.0);
    m[1] = glm::dvec4(d1, 0.0);
    m[2] = glm::dvec4(n, 0.0);
    const glm::dvec3 origin = at.position_m + lateral * right + glm::dvec3(0.0, 0.0, -press);
    m[3] = glm::dvec4(origin, 1.0);
    return m;
  }

  Echo echo(const glm::dvec3& p) const {
    if (p.z > 0.0) return {};  // above the phantom surface: air
    Echo e{SyntheticRegion::Tissue, kTissue_dB, false};
    for (const PhantomObject& o : objects_) {
      const glm::dvec3 d = o.shape == Shape::Sphere
                               ? p - o.centre_m
                               : glm::dvec3(p.x - o.centre_m.x, 0.0, p.z - o.centre_m.z);
      const double r = glm::length(d);
      if (r < o.radius_m) {
        switch (o.inside) {
          case Inside::Tissue:
            e = {SyntheticRegion::Tissue, o.inside_db, false};
            break;
          case Inside::Anechoic:
            e = {SyntheticRegion::Anechoic, std::nullopt, false};
            break;
          case Inside::Reflector:
            e = {SyntheticRegion::Interface, o.inside_db, true};
            break;
        }
      } else if (r < o.radius_m + o.surface_m) {
        const double facing = std::abs(d.z) / r;  // |n_z|: 1 where the beam meets it head-on
        e = {SyntheticRegion::Interface, o.surface_db - kObliqueLoss_dB * (1.0 - facing), true};
      }
    }
    return e;
  }

  // Tissue is Rayleigh speckle (power exponential), a surface a Rician echo; electronic noise
  // adds its own power.
  double echo_intensity(const glm::dvec3& p, std::uint32_t index, std::uint32_t u,
                        std::uint32_t v) const {
    RandomStream random(hash_indices(options_.seed, index, u, v));
    double power = linear(kNoise_dB) * -std::log(random.uniform());
    const double speckle = -std::log(random.uniform());
    const double in_phase = 1.0 + kSpecularSpread * random.normal();
    const double quadrature = kSpecularSpread * random.normal();
    const Echo e = echo(p);
    if (e.level_db) {
      const double fluctuation =
          e.specular ? in_phase * in_phase + quadrature * quadrature : speckle;
      power += linear(*e.level_db + attenuation_db(-p.z)) * fluctuation;
    }
    return intensity_of_db(10.0 * std::log10(power));
  }

  SyntheticOptions options_;
  std::uint32_t width_ = 0;
  std::uint32_t height_ = 0;
  double frame_rate_hz_ = 30.0;
  double speed_m_s_ = 0.01;
  double tremor_phase_[4] = {};
  std::vector<TrackSample> track_;
  std::vector<PhantomObject> objects_;
};

}  // namespace

std::shared_ptr<const SyntheticScene> make_ultrasound_scene(const SyntheticOptions& options) {
  return std::make_shared<UltrasoundScene>(options);
}

}  // namespace echoslice::io::detail
