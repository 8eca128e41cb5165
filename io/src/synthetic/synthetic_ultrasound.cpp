// Synthetic tracked freehand ultrasound: a linear probe (default 128 × 160 pixels of
// 0.3 mm) swept by hand at 8–15 mm/s and 25–35 frames/s over a gel phantom holding a
// bright sphere, an anechoic cyst, a vessel with a bright wall and three thin wires.

#include <algorithm>
#include <cmath>
#include <numbers>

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
constexpr double kBackground = 0.1;

enum class Shape { Sphere, CylinderY };

struct PhantomObject {
  const char* name;
  Shape shape;
  glm::dvec3 centre_m;
  double radius_m;
  double echogenicity;
  double wall_m;  // bright wall thickness outside the radius (vessels), 0: none
  double wall_echogenicity;
};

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
    objects_ = {
        {"sphere",
         Shape::Sphere,
         {mid.x + 6e-3 + jitter(2e-3), mid.y + jitter(0.1 * length), -20e-3 + jitter(3e-3)},
         std::min(5e-3, 0.45 * length + 1e-3),
         0.9,
         0.0,
         0.0},
        {"cyst",
         Shape::Sphere,
         {mid.x - 8e-3 + jitter(2e-3), mid.y + jitter(0.1 * length), -30e-3 + jitter(3e-3)},
         std::min(4e-3, 0.4 * length + 1e-3),
         0.02,
         0.0,
         0.0},
        {"vessel",
         Shape::CylinderY,
         {mid.x - 2e-3 + jitter(2e-3), 0.0, -12e-3 + jitter(2e-3)},
         2.2e-3,
         0.03,
         0.7e-3,
         0.85},
        {"wire_left", Shape::CylinderY, {mid.x - 10e-3, 0.0, -38e-3}, 0.5e-3, 1.0, 0.0, 0.0},
        {"wire_centre", Shape::CylinderY, {mid.x, 0.0, -40e-3}, 0.5e-3, 1.0, 0.0, 0.0},
        {"wire_right", Shape::CylinderY, {mid.x + 10e-3, 0.0, -42e-3}, 0.5e-3, 1.0, 0.0, 0.0},
    };
  }

  ScanGeometry geometry() const override {
    CartesianGeometry g;
    g.spacing_m = {kPixel_m, kPixel_m};
    g.origin_m = {-0.5 * width_ * kPixel_m, 0.0};
    return g;
  }

  double density(const glm::dvec3& p, double /*time_s*/) const override {
    if (p.z > 0.0) return 0.0;  // above the phantom surface: air
    double echo = kBackground;
    for (const PhantomObject& o : objects_) {
      const glm::dvec3 d = p - o.centre_m;
      const double r = o.shape == Shape::Sphere ? glm::length(d) : std::hypot(d.x, d.z);
      if (r < o.radius_m) {
        echo = o.echogenicity;
      } else if (o.wall_m > 0.0 && r < o.radius_m + o.wall_m) {
        echo = o.wall_echogenicity;
      }
    }
    return echo;
  }

  Scan scan(std::uint32_t index) const override {
    Scan scan;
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
        RandomStream random(hash_indices(options_.seed, index, u, v));
        // Rayleigh-distributed amplitude speckle, depth attenuation partly compensated by
        // the scanner's gain, then log compression over 30 dB as a scanner displays it.
        const double rayleigh = std::sqrt(-2.0 * std::log(random.uniform())) / 1.2533;
        const double attenuation = 0.6 + 0.4 * std::exp(q.y / -0.04);
        const double amplitude =
            std::sqrt(density(p, scan.timestamp_s)) * rayleigh * attenuation + 1e-3;
        const double intensity = (20.0 * std::log10(amplitude) + 20.0) / 30.0;
        store_intensity(scan.pixels, static_cast<std::size_t>(v) * width_ + u,
                        options_.pixel_format, intensity);
      }
    }
    return scan;
  }

  std::string ground_truth_toml() const override {
    std::string out = fmt::format(
        "# Ground truth of a synthetic freehand ultrasound sweep (echoslice synth, seed {}).\n"
        "# World: x, y on the phantom surface (z = 0), z up, metres. Echogenicity is\n"
        "# background {} inside the phantom (z < 0), 0 above; objects override it in order.\n"
        "kind = \"ultrasound\"\nseed = {}\nframe_rate_hz = {}\nspeed_m_per_s = {}\n"
        "start_time_s = {}\nbackground = {}\n",
        options_.seed, kBackground, options_.seed, frame_rate_hz_, speed_m_s_, kStartTime_s,
        kBackground);
    for (const PhantomObject& o : objects_) {
      out += fmt::format(
          "\n[[object]]\nname = \"{}\"\nshape = \"{}\"\ncentre_m = [{}, {}, {}]\nradius_m = {}\n"
          "echogenicity = {}\nwall_m = {}\nwall_echogenicity = {}\n",
          o.name, o.shape == Shape::Sphere ? "sphere" : "cylinder along y", o.centre_m.x,
          o.centre_m.y, o.centre_m.z, o.radius_m, o.echogenicity, o.wall_m, o.wall_echogenicity);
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
