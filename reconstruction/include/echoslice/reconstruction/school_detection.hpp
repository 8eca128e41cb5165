#pragma once
// Fish schools as the pings arrive (docs/rendering.md, "Schools"), in the spirit of
// Echoview's school detection and the SHAPES algorithm (Barange 1994; Coetzee 2000):
// - in each ping, the samples above the seabed (seabed.hpp) whose intensity reaches the
//   threshold are grouped into regions of 8-connected samples; a region of fewer than
//   `min_samples` is speckle and dropped;
// - a region joins an open school when one of its samples lies within `link_distance_m`, plus
//   the distance the transducer moved since, of one of that school's samples of its latest
//   ping; a region that joins several merges them; one that joins none opens a school;
// - a school not joined for `close_after_pings` pings closes; it is reported if it is at
//   least `min_length_m` long (its bounds' largest horizontal side), `min_height_m` high and
//   `min_volume_m3` in volume, else dropped.
// Each sample counts with its physical volume: its cell's area in the scan plane (ρ·Δφ·Δρ in a
// fan, spacing² in a cartesian image) times its distance ahead of the previous ping's plane
// (the slab swept since that ping; 0 for the first, and where a turning fan swings back
// over water it swept already). No voxels.

#include <cstdint>
#include <optional>
#include <vector>

#include <glm/vec3.hpp>

#include "echoslice/io/core/scan.hpp"

namespace echoslice::reconstruction {

struct SchoolDetection {
  double threshold = 0.5;  // intensity in [0, 1]
  std::uint32_t min_samples = 4;
  double link_distance_m = 2.0;
  std::uint32_t close_after_pings = 2;
  double min_length_m = 2.0;
  double min_height_m = 1.0;
  double min_volume_m3 = 10.0;
};

struct School {
  std::uint64_t id = 0;  // from 1, in the order schools open
  bool open = true;
  glm::dvec3 centroid_m{0.0};  // volume-weighted, world
  glm::dvec3 bounds_min_m{0.0};
  glm::dvec3 bounds_max_m{0.0};
  double volume_m3 = 0.0;
  double mean_intensity = 0.0;          // volume-weighted
  std::optional<double> mean_db;        // 10·log10 of the volume-weighted mean linear level
  std::optional<double> biomass_index;  // Σ linear level · volume (Σ sv·V for Sv data)
  std::uint64_t first_ping = 0;         // scan sequences
  std::uint64_t last_ping = 0;
  double first_time_s = 0.0;
  double last_time_s = 0.0;
  std::uint64_t samples = 0;

  double depth_m() const { return -centroid_m.z; }  // world z up from the sea surface
};

// What one ping did to the schools.
struct SchoolEvents {
  std::vector<std::uint64_t> opened;
  std::vector<std::uint64_t> grown;
  std::vector<std::uint64_t> closed;   // and reported
  std::vector<std::uint64_t> merged;   // ids absorbed into another (no longer listed)
  std::vector<std::uint64_t> dropped;  // closed below the minimum size
};

class SchoolDetector {
 public:
  explicit SchoolDetector(SchoolDetection rule = {}) : rule_(rule) {}

  // One ping: its valid extent and, per column, the row coordinate where its seabed begins
  // (empty: none). Pings arrive in time order.
  SchoolEvents add(const io::Scan& scan, const io::PixelRect& valid,
                   const std::vector<float>& seabed_rows);
  // Closes every open school (the end of a survey).
  SchoolEvents finish();

  // Open schools and the reported closed ones, by id.
  std::vector<School> schools() const;
  const SchoolDetection& rule() const { return rule_; }
  void set_threshold(double threshold) { rule_.threshold = threshold; }

 private:
  struct Sums {
    double volume = 0.0;
    glm::dvec3 weighted_position{0.0};
    double weighted_intensity = 0.0;
    double weighted_linear = 0.0;
    bool has_db = false;
    glm::dvec3 lo{0.0}, hi{0.0};
    std::uint64_t samples = 0;
  };
  struct Track {
    School school;
    Sums sums;
    glm::dvec3 last_lo{0.0}, last_hi{0.0};  // bounds of its samples in its latest ping
    glm::dvec3 last_origin{0.0};            // that ping's transducer
    std::vector<glm::dvec3> last_samples;   // its samples in that ping, world
    std::uint64_t last_ping_index = 0;
  };
  void close(Track& track, SchoolEvents& events);
  static void update(Track& track);

  SchoolDetection rule_;
  std::vector<Track> open_;
  std::vector<School> closed_;
  std::uint64_t next_id_ = 1;
  std::uint64_t pings_ = 0;
  bool has_previous_ = false;
  glm::dvec3 previous_origin_{0.0};
  glm::dvec3 previous_normal_{0.0};
};

}  // namespace echoslice::reconstruction
