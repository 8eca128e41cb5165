// Synthetic multibeam sonar survey: a vessel at 2.5–4 m/s pinging at 1.2–1.8 Hz with an
// ME70-like downward fan (45 beams over 140°, 0–100 m), rolling, pitching and heaving over a
// sea bottom with fish schools drifting slowly below it. Echoes are modelled as volume
// backscattering strength Sv in dB (seabed −20 to −10 dB, schools −55 to −30 dB, noise about
// −75 dB, as EK/ME70 echograms show them) and stored linear in dB between
// kSyntheticSonarDbAtZero and kSyntheticSonarDbAtOne.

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
constexpr double kStartTime_s = 1700000000.0;
constexpr double kDraft_m = 6.0;  // transducer depth below the surface
constexpr double kNoise_dB = -75.0;
// A weak scattering layer (zooplankton) and the transducer's ringing near range 0.
constexpr double kPlankton_dB = -62.0;
constexpr double kPlanktonDepth_m = 16.0;
constexpr double kPlanktonHalfWidth_m = 3.0;
constexpr double kRinging_dB = -20.0;
constexpr double kRingingRange_m = 0.8;
// A school's Sv rises with the density of fish from its edge level to its peak.
constexpr double kSchoolEdge_dB = -55.0;
// The seabed echo: its surface level falls 1 dB a metre over a layer as deep as a pulse and
// a beam footprint spread it, then quickly (sub-bottom).
constexpr double kSeabedLayer_m = 5.0;
constexpr double kSeabedDecay_dB_per_m = 1.0;
constexpr double kSubBottomDecay_dB_per_m = 12.0;
// Speckle: the mean of this many exponential (single-look) intensities, as Sv samples
// averaged over a few range cells fluctuate (gamma, shape 4: ±2.3 dB).
constexpr int kSpeckleLooks = 4;

double linear(double db) { return std::pow(10.0, db / 10.0); }

// Sv in dB on the synthetic scans' intensity scale.
double intensity_of_db(double db) {
  return (db - kSyntheticSonarDbAtZero) / (kSyntheticSonarDbAtOne - kSyntheticSonarDbAtZero);
}

struct Lobe {
  glm::dvec3 offset;  // in units of the school's semi-axes
  double radius;      // same units
  double weight;
};

struct School {
  glm::dvec3 centre_m;     // at kStartTime_s
  glm::dvec3 semi_axes_m;  // along its heading, across, vertical
  double heading_rad;
  glm::dvec3 drift_m_per_s;
  double peak_db;
  std::vector<Lobe> lobes;

  // r² in units of the semi-axes: inside the school below 1.
  double radius2(const glm::dvec3& p, double t) const {
    const glm::dvec3 q = unit(p, t);
    return glm::dot(q, q);
  }

  // Sv in dB inside the school; none outside.
  std::optional<double> sv_db(const glm::dvec3& p, double t) const {
    const glm::dvec3 q = unit(p, t);
    const double r2 = glm::dot(q, q);
    if (r2 >= 1.0) return std::nullopt;
    // A soft-edged ellipsoid whose inside is structured by denser lobes and thinner gaps.
    double structure = 0.35;
    for (const Lobe& lobe : lobes) {
      const glm::dvec3 e = q - lobe.offset;
      structure += lobe.weight * std::exp(-glm::dot(e, e) / (lobe.radius * lobe.radius));
    }
    // Sv is proportional to the number of fish in a cubic metre.
    const double fill = std::min(1.0, structure) * std::sqrt(1.0 - r2);
    return std::max(kSchoolEdge_dB, peak_db + 10.0 * std::log10(fill));
  }

  // The point in the school's frame, in units of its semi-axes.
  glm::dvec3 unit(const glm::dvec3& p, double t) const {
    const glm::dvec3 c = centre_m + drift_m_per_s * (t - kStartTime_s);
    const glm::dvec3 d = p - c;
    const glm::dvec3 along(std::sin(heading_rad), std::cos(heading_rad), 0.0);
    const glm::dvec3 across(std::cos(heading_rad), -std::sin(heading_rad), 0.0);
    return {glm::dot(d, along) / semi_axes_m.x, glm::dot(d, across) / semi_axes_m.y,
            d.z / semi_axes_m.z};
  }
};

struct Bottom {
  double base_depth_m;
  double slope_x;  // depth change per metre east
  double amplitude_m;
  double wavelength_x_m;
  double wavelength_y_m;
  double phase;
  // Sv at the bottom surface: sv_db plus patches (sediment changes) of ±patch_db.
  double sv_db;
  double patch_db;
  double patch_wavelength_m;
  double patch_phase;

  double depth(double x, double y) const {
    return base_depth_m + slope_x * x +
           amplitude_m * std::sin(2 * kPi * x / wavelength_x_m + phase) *
               std::cos(2 * kPi * y / wavelength_y_m);
  }

  // Metres below the bottom surface (negative above it).
  double below(const glm::dvec3& p) const { return -p.z - depth(p.x, p.y); }

  // Sv in dB at and under the bottom surface; none above it.
  std::optional<double> sv_at_db(const glm::dvec3& p) const {
    const double b = below(p);
    if (b < 0.0) return std::nullopt;
    const double surface = sv_db + patch_db *
                                       std::sin(2 * kPi * p.x / patch_wavelength_m + patch_phase) *
                                       std::cos(2 * kPi * p.y / (1.6 * patch_wavelength_m));
    if (b < kSeabedLayer_m) return surface - kSeabedDecay_dB_per_m * b;
    return surface - kSeabedDecay_dB_per_m * kSeabedLayer_m -
           kSubBottomDecay_dB_per_m * (b - kSeabedLayer_m);
  }
};

class SonarScene final : public SyntheticScene {
 public:
  explicit SonarScene(const SyntheticOptions& options) : options_(options) {
    width_ = options.width ? options.width : 45;
    height_ = options.height ? options.height : 256;
    RandomStream random(hash_indices(options.seed, 0x50a4));
    ping_rate_hz_ = random.uniform(1.2, 1.8);
    speed_m_s_ = random.uniform(2.5, 4.0);
    heading0_rad_ = random.uniform(0.0, 2 * kPi);
    for (double& phase : attitude_phase_) phase = random.uniform(0.0, 2 * kPi);
    const double dt = 1.0 / ping_rate_hz_;
    const double turn = [&] {
      switch (options.track) {
        case SyntheticTrack::Straight:
          return 0.0;
        case SyntheticTrack::Turn:
          return random.sign() * kPi / 2;
        case SyntheticTrack::Zigzag:
          return 70.0 * kDeg;
        case SyntheticTrack::Loop:
          return random.sign() * 2 * kPi;
      }
      return 0.0;
    }();
    track_ = integrate_track(options.track, options.pings, dt, speed_m_s_, heading0_rad_, turn,
                             std::max(8u, options.pings / 4));

    bottom_.base_depth_m = random.uniform(60.0, 80.0);
    bottom_.slope_x = random.uniform(-0.03, 0.03);
    bottom_.amplitude_m = random.uniform(2.0, 5.0);
    bottom_.wavelength_x_m = random.uniform(80.0, 160.0);
    bottom_.wavelength_y_m = random.uniform(100.0, 200.0);
    bottom_.phase = random.uniform(0.0, 2 * kPi);

    const int school_count = 1 + static_cast<int>(random.uniform() * 3.0);
    for (int s = 0; s < school_count; ++s) {
      School school;
      const double fraction = (s + 1.0) / (school_count + 1.0);
      const TrackSample& at =
          track_[static_cast<std::size_t>(fraction * static_cast<double>(track_.size() - 1))];
      const glm::dvec3 across(std::cos(at.heading_rad), -std::sin(at.heading_rad), 0.0);
      const double depth = random.uniform(18.0, 40.0);
      school.centre_m = at.position_m + random.uniform(-15.0, 15.0) * across;
      school.centre_m.z = -depth;
      // Herring and capelin schools span tens of metres, a few metres high.
      school.semi_axes_m = {random.uniform(12.0, 25.0), random.uniform(8.0, 16.0),
                            random.uniform(3.0, 6.0)};
      school.heading_rad = random.uniform(0.0, 2 * kPi);
      const double drift_speed = random.uniform(0.05, 0.3);
      const double drift_dir = random.uniform(0.0, 2 * kPi);
      school.drift_m_per_s = {drift_speed * std::sin(drift_dir), drift_speed * std::cos(drift_dir),
                              0.0};
      // Placed so that it is under the track point when the vessel passes it.
      const double pass_time = fraction * static_cast<double>(track_.size() - 1) * dt;
      school.centre_m -= school.drift_m_per_s * pass_time;
      school.peak_db = random.uniform(-36.0, -30.0);
      const int lobe_count = 4 + static_cast<int>(random.uniform() * 5.0);
      for (int l = 0; l < lobe_count; ++l) {
        school.lobes.push_back(
            {{random.uniform(-0.6, 0.6), random.uniform(-0.6, 0.6), random.uniform(-0.5, 0.5)},
             random.uniform(0.15, 0.35),
             random.uniform(0.3, 0.8)});
      }
      schools_.push_back(std::move(school));
    }
    // Drawn after the schools, so that geometry and schools stay those of earlier versions.
    bottom_.sv_db = random.uniform(-14.0, -12.0);
    bottom_.patch_db = random.uniform(0.5, 1.5);
    bottom_.patch_wavelength_m = random.uniform(30.0, 60.0);
    bottom_.patch_phase = random.uniform(0.0, 2 * kPi);
  }

  ScanGeometry geometry() const override {
    FanGeometry fan;
    fan.angle_start_deg = -70.0;
    fan.angle_stop_deg = 70.0;
    fan.range_start_m = 0.0;
    fan.range_stop_m = 100.0;
    return fan;
  }

  double density(const glm::dvec3& p, double t) const override {
    const double sv = objects_sv(p, t);
    return sv > 0.0 ? std::clamp(intensity_of_db(10.0 * std::log10(sv)), 0.0, 1.0) : 0.0;
  }

  SyntheticRegion region(const glm::dvec3& p, double t) const override {
    for (const School& school : schools_) {
      if (school.radius2(p, t) < 1.0) return SyntheticRegion::School;
    }
    const double below = bottom_.below(p);
    if (below < 0.0) return SyntheticRegion::None;
    return below < kSeabedLayer_m ? SyntheticRegion::Seabed : SyntheticRegion::SubBottom;
  }

  Scan scan(std::uint32_t index) const override {
    Scan scan;
    // Sv-like dB over [kSyntheticSonarDbAtZero, kSyntheticSonarDbAtOne].
    scan.metadata = {Modality::Sonar,
                     DbScale{DbQuantity::Sv, kSyntheticSonarDbAtZero, kSyntheticSonarDbAtOne}};
    scan.sequence = index;
    const double dt = 1.0 / ping_rate_hz_;
    RandomStream jitter(hash_indices(options_.seed, 0x7197, index));
    scan.timestamp_s = kStartTime_s + index * dt + jitter.uniform(-0.02, 0.02);
    const double t = scan.timestamp_s - kStartTime_s;
    scan.pose = pose(track_[index], t);
    scan.geometry = geometry();
    scan.pixel_format = options_.pixel_format;
    scan.width = width_;
    scan.height = height_;
    scan.pixels.resize(static_cast<std::size_t>(width_) * height_ *
                       bytes_per_pixel(options_.pixel_format));

    const auto& fan = std::get<FanGeometry>(scan.geometry);
    for (std::uint32_t row = 0; row < height_; ++row) {
      const double range = sample_range_m(fan, height_, row);
      for (std::uint32_t column = 0; column < width_; ++column) {
        const double phi = beam_angle_deg(fan, width_, column) * kDeg;
        const glm::dvec3 p(scan.pose *
                           glm::dvec4(range * std::sin(phi), range * std::cos(phi), 0.0, 1.0));
        const double intensity = echo_intensity(p, scan.timestamp_s, range, index, column, row);
        store_intensity(scan.pixels, static_cast<std::size_t>(row) * width_ + column,
                        options_.pixel_format, intensity);
      }
    }
    return scan;
  }

  std::string ground_truth_toml() const override {
    std::string out = fmt::format(
        "# Ground truth of a synthetic sonar survey (echoslice synth, seed {}).\n"
        "# World: x east, y north, z up, metres; times in seconds on the scans' clock.\n"
        "# Sv (dB) of schools and bottom, summed as linear backscatter with plankton, ringing\n"
        "# and noise, times speckle (mean of {} exponentials), is stored as\n"
        "# intensity = (Sv − db_at_zero) / (db_at_one − db_at_zero), clamped to [0, 1];\n"
        "# density(p, t) is that of schools and bottom alone, before speckle and noise.\n"
        "kind = \"sonar\"\nseed = {}\nping_rate_hz = {}\nspeed_m_per_s = {}\n"
        "start_time_s = {}\ndraft_m = {}\nquantity = \"Sv\"\ndb_at_zero = {}\ndb_at_one = {}\n"
        "noise_db = {}\nspeckle_looks = {}\n"
        "# plankton: plankton_db·exp(−((depth − plankton_depth_m)/plankton_half_width_m)²)\n"
        "plankton_db = {}\nplankton_depth_m = {}\nplankton_half_width_m = {}\n"
        "# ringing: ringing_db + 10·log10(exp(−range/ringing_range_m))\n"
        "ringing_db = {}\nringing_range_m = {}\n\n",
        options_.seed, kSpeckleLooks, options_.seed, ping_rate_hz_, speed_m_s_, kStartTime_s,
        kDraft_m, kSyntheticSonarDbAtZero, kSyntheticSonarDbAtOne, kNoise_dB, kSpeckleLooks,
        kPlankton_dB, kPlanktonDepth_m, kPlanktonHalfWidth_m, kRinging_dB, kRingingRange_m);
    out += fmt::format(
        "# depth(x, y) = base_depth_m + slope_x·x + amplitude_m·sin(2πx/wavelength_x_m + phase)"
        "·cos(2πy/wavelength_y_m);\n"
        "# at the surface Sv = sv_db + patch_db·sin(2πx/patch_wavelength_m + patch_phase)"
        "·cos(2πy/(1.6·patch_wavelength_m)),\n"
        "# falling layer_decay_db_per_m over layer_m (region seabed), then\n"
        "# sub_bottom_decay_db_per_m (region sub-bottom)\n"
        "[bottom]\nbase_depth_m = {}\nslope_x = {}\namplitude_m = {}\nwavelength_x_m = {}\n"
        "wavelength_y_m = {}\nphase = {}\nsv_db = {}\npatch_db = {}\npatch_wavelength_m = {}\n"
        "patch_phase = {}\nlayer_m = {}\nlayer_decay_db_per_m = {}\n"
        "sub_bottom_decay_db_per_m = {}\n",
        bottom_.base_depth_m, bottom_.slope_x, bottom_.amplitude_m, bottom_.wavelength_x_m,
        bottom_.wavelength_y_m, bottom_.phase, bottom_.sv_db, bottom_.patch_db,
        bottom_.patch_wavelength_m, bottom_.patch_phase, kSeabedLayer_m, kSeabedDecay_dB_per_m,
        kSubBottomDecay_dB_per_m);
    for (const School& s : schools_) {
      out += fmt::format(
          "\n# ellipsoid around centre_m + drift·(t − start_time_s); semi-axes along the\n"
          "# heading, across it, vertical; Sv = max(edge_db, peak_db + 10·log10(fill)),\n"
          "# fill = min(1, 0.35 + Σ lobes)·sqrt(1 − r²)\n"
          "[[school]]\ncentre_m = [{}, {}, {}]\nsemi_axes_m = [{}, {}, {}]\nheading_deg = {}\n"
          "drift_m_per_s = [{}, {}, {}]\npeak_db = {}\nedge_db = {}\n",
          s.centre_m.x, s.centre_m.y, s.centre_m.z, s.semi_axes_m.x, s.semi_axes_m.y,
          s.semi_axes_m.z, s.heading_rad / kDeg, s.drift_m_per_s.x, s.drift_m_per_s.y,
          s.drift_m_per_s.z, s.peak_db, kSchoolEdge_dB);
      out += "lobes = [\n";
      for (const Lobe& l : s.lobes) {
        out += fmt::format("  {{ offset = [{}, {}, {}], radius = {}, weight = {} }},\n", l.offset.x,
                           l.offset.y, l.offset.z, l.radius, l.weight);
      }
      out += "]\n";
    }
    return out;
  }

 private:
  // Plane x → starboard, plane y → down, plane normal → forward, after pitch and roll.
  glm::dmat4 pose(const TrackSample& at, double t) const {
    const double sway = options_.stabilised ? 0.0 : 1.0;
    const double roll = sway * (3.0 * kDeg * std::sin(2 * kPi * t / 7.0 + attitude_phase_[0]) +
                                1.0 * kDeg * std::sin(2 * kPi * t / 3.1 + attitude_phase_[1]));
    const double pitch = sway * 1.5 * kDeg * std::sin(2 * kPi * t / 5.3 + attitude_phase_[2]);
    const double heave = 0.3 * std::sin(2 * kPi * t / 8.5 + attitude_phase_[3]);
    const double h = at.heading_rad;
    const glm::dvec3 forward(std::sin(h), std::cos(h), 0.0);
    const glm::dvec3 starboard(std::cos(h), -std::sin(h), 0.0);
    const glm::dvec3 up(0.0, 0.0, 1.0);
    const glm::dvec3 f = forward * std::cos(pitch) + up * std::sin(pitch);
    const glm::dvec3 u1 = up * std::cos(pitch) - forward * std::sin(pitch);
    const glm::dvec3 s = starboard * std::cos(roll) - u1 * std::sin(roll);
    const glm::dvec3 u = u1 * std::cos(roll) + starboard * std::sin(roll);
    glm::dmat4 m(1.0);
    m[0] = glm::dvec4(s, 0.0);
    m[1] = glm::dvec4(-u, 0.0);
    m[2] = glm::dvec4(f, 0.0);
    m[3] = glm::dvec4(at.position_m.x, at.position_m.y, -kDraft_m + heave, 1.0);
    return m;
  }

  // Linear backscatter (10^(Sv/10)) of schools and bottom; 0 where neither is.
  double objects_sv(const glm::dvec3& p, double t) const {
    double sv = 0.0;
    for (const School& school : schools_) {
      if (const auto db = school.sv_db(p, t)) sv += linear(*db);
    }
    if (const auto db = bottom_.sv_at_db(p)) sv += linear(*db);
    return sv;
  }

  double echo_intensity(const glm::dvec3& p, double time_s, double range_m, std::uint32_t ping,
                        std::uint32_t column, std::uint32_t row) const {
    RandomStream random(hash_indices(options_.seed, ping, column, row));
    const double depth = -p.z;
    const double plankton = (depth - kPlanktonDepth_m) / kPlanktonHalfWidth_m;
    const double mean =
        objects_sv(p, time_s) + linear(kPlankton_dB) * std::exp(-plankton * plankton) +
        linear(kRinging_dB) * std::exp(-range_m / kRingingRange_m) + linear(kNoise_dB);
    double speckle = 0.0;
    for (int look = 0; look < kSpeckleLooks; ++look) speckle -= std::log(random.uniform());
    speckle /= kSpeckleLooks;
    return intensity_of_db(10.0 * std::log10(mean * speckle));
  }

  SyntheticOptions options_;
  std::uint32_t width_ = 0;
  std::uint32_t height_ = 0;
  double ping_rate_hz_ = 1.5;
  double speed_m_s_ = 3.0;
  double heading0_rad_ = 0.0;
  double attitude_phase_[4] = {};
  std::vector<TrackSample> track_;
  Bottom bottom_{};
  std::vector<School> schools_;
};

}  // namespace

std::shared_ptr<const SyntheticScene> make_sonar_scene(const SyntheticOptions& options) {
  return std::make_shared<SonarScene>(options);
}

}  // namespace echoslice::io::detail
