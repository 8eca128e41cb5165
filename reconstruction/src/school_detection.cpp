#include "echoslice/reconstruction/school_detection.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <unordered_map>
#include <variant>

#include <glm/common.hpp>
#include <glm/geometric.hpp>
#include <glm/gtc/type_precision.hpp>
#include <glm/mat4x4.hpp>

#include "echoslice/io/core/assert.hpp"

namespace echoslice::reconstruction {

namespace {

// One ping's region of connected member samples, with its sums.
struct Region {
  double volume = 0.0;
  glm::dvec3 weighted_position{0.0};
  double weighted_intensity = 0.0;
  double weighted_linear = 0.0;
  glm::dvec3 lo{std::numeric_limits<double>::infinity()};
  glm::dvec3 hi{-std::numeric_limits<double>::infinity()};
  std::uint64_t samples = 0;
  std::vector<glm::dvec3> positions;
};

// A sample's cell area in its plane (m²): a fan's ρ·Δφ·Δρ; a cartesian image's spacing².
class CellArea {
 public:
  CellArea(const io::Scan& scan) : scan_(scan) {
    if (const auto* fan = std::get_if<io::FanGeometry>(&scan.geometry)) {
      fan_ = fan;
      range_step_m_ = (fan->range_stop_m - fan->range_start_m) / scan.height;
      beam_width_rad_.resize(scan.width);
      for (std::uint32_t c = 0; c < scan.width; ++c) {
        // Half the spacing to each neighbour (one neighbour's spacing at the edges).
        const auto angle = [&](double column) {
          return io::beam_angle_deg(*fan, scan.width, column) * std::numbers::pi / 180.0;
        };
        const double left = c > 0 ? angle(c) - angle(c - 1.0) : angle(c + 1.0) - angle(c);
        const double right =
            c + 1 < scan.width ? angle(c + 1.0) - angle(c) : angle(c) - angle(c - 1.0);
        beam_width_rad_[c] = scan.width > 1 ? std::abs(0.5 * (left + right))
                                            : std::abs(fan->angle_stop_deg - fan->angle_start_deg) *
                                                  std::numbers::pi / 180.0;
      }
    } else {
      const auto& g = std::get<io::CartesianGeometry>(scan.geometry);
      cartesian_area_m2_ = std::abs(g.spacing_m[0] * g.spacing_m[1]);
    }
  }

  double operator()(std::uint32_t u, std::uint32_t v) const {
    if (!fan_) return cartesian_area_m2_;
    return io::sample_range_m(*fan_, scan_.height, v) * beam_width_rad_[u] * range_step_m_;
  }

 private:
  const io::Scan& scan_;
  const io::FanGeometry* fan_ = nullptr;
  double range_step_m_ = 0.0;
  std::vector<double> beam_width_rad_;
  double cartesian_area_m2_ = 0.0;
};

bool boxes_within(const glm::dvec3& a_lo, const glm::dvec3& a_hi, const glm::dvec3& b_lo,
                  const glm::dvec3& b_hi, double distance) {
  for (int i = 0; i < 3; ++i) {
    if (a_lo[i] > b_hi[i] + distance || b_lo[i] > a_hi[i] + distance) return false;
  }
  return true;
}

// Whether a point of `a` lies within `distance` of a point of `b`: b hashed into cubes of
// that side, each point of a looked up in the 27 cubes around it.
bool points_within(const std::vector<glm::dvec3>& a, const std::vector<glm::dvec3>& b,
                   double distance) {
  const auto cube = [&](const glm::dvec3& p) { return glm::i64vec3(glm::floor(p / distance)); };
  const auto key = [](const glm::i64vec3& c) {
    return static_cast<std::uint64_t>(c.x * 73856093) ^ static_cast<std::uint64_t>(c.y * 19349663) ^
           static_cast<std::uint64_t>(c.z * 83492791);
  };
  std::unordered_multimap<std::uint64_t, const glm::dvec3*> cubes;
  cubes.reserve(b.size());
  for (const glm::dvec3& p : b) cubes.emplace(key(cube(p)), &p);
  const double d2 = distance * distance;
  for (const glm::dvec3& p : a) {
    const glm::i64vec3 c = cube(p);
    for (std::int64_t dz = -1; dz <= 1; ++dz) {
      for (std::int64_t dy = -1; dy <= 1; ++dy) {
        for (std::int64_t dx = -1; dx <= 1; ++dx) {
          const auto [first, last] = cubes.equal_range(key(c + glm::i64vec3(dx, dy, dz)));
          for (auto it = first; it != last; ++it) {
            const glm::dvec3 d = *it->second - p;
            if (glm::dot(d, d) <= d2) return true;
          }
        }
      }
    }
  }
  return false;
}

}  // namespace

SchoolEvents SchoolDetector::add(const io::Scan& scan, const io::PixelRect& valid,
                                 const std::vector<float>& seabed_rows) {
  SchoolEvents events;
  ++pings_;
  const glm::dvec3 origin(scan.pose[3]);
  const glm::dvec3 normal = glm::normalize(glm::dvec3(scan.pose[2]));
  const std::optional<io::DbScale>& db = scan.metadata.db;

  // Members: at or above the threshold, in the valid extent, above the seabed.
  const std::uint32_t w = valid.width, h = valid.height;
  std::vector<std::int32_t> label(std::size_t{w} * h, -1);  // -1 none, -2 member, else region
  for (std::uint32_t j = 0; j < h; ++j) {
    for (std::uint32_t i = 0; i < w; ++i) {
      const std::uint32_t u = valid.x + i, v = valid.y + j;
      if (!seabed_rows.empty() && !(v + 0.5 < seabed_rows[u])) continue;
      if (scan.intensity(u, v) >= rule_.threshold) label[std::size_t{j} * w + i] = -2;
    }
  }
  // 8-connected regions, flood-filled.
  const CellArea area(scan);
  std::vector<Region> regions;
  std::vector<std::uint32_t> stack;
  for (std::size_t start = 0; start < label.size(); ++start) {
    if (label[start] != -2) continue;
    const auto id = static_cast<std::int32_t>(regions.size());
    Region region;
    label[start] = id;
    stack.assign(1, static_cast<std::uint32_t>(start));
    while (!stack.empty()) {
      const std::uint32_t at = stack.back();
      stack.pop_back();
      const std::uint32_t i = at % w, j = at / w;
      const std::uint32_t u = valid.x + i, v = valid.y + j;
      const glm::dvec2 plane =
          io::pixel_centre_on_plane(scan.geometry, scan.width, scan.height, u, v);
      const glm::dvec3 world(scan.pose * glm::dvec4(plane, 0.0, 1.0));
      // The slab swept since the previous ping, at this sample (forward only).
      const double thickness =
          has_previous_ ? std::max(0.0, glm::dot(previous_normal_, world - previous_origin_)) : 0.0;
      const double volume = area(u, v) * thickness;
      const double intensity = scan.intensity(u, v);
      region.volume += volume;
      region.weighted_position += volume * world;
      region.weighted_intensity += volume * intensity;
      if (db) region.weighted_linear += volume * std::pow(10.0, db->db(intensity) / 10.0);
      region.lo = glm::min(region.lo, world);
      region.hi = glm::max(region.hi, world);
      region.positions.push_back(world);
      ++region.samples;
      for (int dj = -1; dj <= 1; ++dj) {
        for (int di = -1; di <= 1; ++di) {
          const std::int64_t ni = static_cast<std::int64_t>(i) + di;
          const std::int64_t nj = static_cast<std::int64_t>(j) + dj;
          if (ni < 0 || nj < 0 || ni >= w || nj >= h) continue;
          const std::size_t n = static_cast<std::size_t>(nj) * w + static_cast<std::size_t>(ni);
          if (label[n] != -2) continue;
          label[n] = id;
          stack.push_back(static_cast<std::uint32_t>(n));
        }
      }
    }
    regions.push_back(region);
  }

  // Each region big enough joins the open schools near it (merging them) or opens one.
  for (const Region& region : regions) {
    if (region.samples < rule_.min_samples) continue;
    std::vector<std::size_t> near;
    for (std::size_t t = 0; t < open_.size(); ++t) {
      // The pings between have moved the fan on: the reach grows by that.
      const double reach = rule_.link_distance_m + glm::distance(origin, open_[t].last_origin);
      if (boxes_within(region.lo, region.hi, open_[t].last_lo, open_[t].last_hi, reach) &&
          points_within(region.positions, open_[t].last_samples, reach)) {
        near.push_back(t);
      }
    }
    std::size_t into;
    if (near.empty()) {
      Track track;
      track.school.id = next_id_++;
      track.school.first_ping = scan.sequence;
      track.school.first_time_s = scan.timestamp_s;
      track.sums.lo = region.lo;
      track.sums.hi = region.hi;
      track.last_lo = region.lo;
      track.last_hi = region.hi;
      track.last_ping_index = pings_;
      track.last_origin = origin;
      track.last_samples = region.positions;
      open_.push_back(track);
      into = open_.size() - 1;
      events.opened.push_back(track.school.id);
    } else {
      // The oldest school keeps its id; the others are absorbed.
      std::sort(near.begin(), near.end(), [&](std::size_t a, std::size_t b) {
        return open_[a].school.id < open_[b].school.id;
      });
      into = near.front();
      for (std::size_t k = near.size(); k-- > 1;) {
        Track& other = open_[near[k]];
        Track& keep = open_[into];
        keep.sums.volume += other.sums.volume;
        keep.sums.weighted_position += other.sums.weighted_position;
        keep.sums.weighted_intensity += other.sums.weighted_intensity;
        keep.sums.weighted_linear += other.sums.weighted_linear;
        keep.sums.samples += other.sums.samples;
        keep.sums.lo = glm::min(keep.sums.lo, other.sums.lo);
        keep.sums.hi = glm::max(keep.sums.hi, other.sums.hi);
        keep.last_lo = glm::min(keep.last_lo, other.last_lo);
        keep.last_hi = glm::max(keep.last_hi, other.last_hi);
        keep.last_samples.insert(keep.last_samples.end(), other.last_samples.begin(),
                                 other.last_samples.end());
        if (other.school.first_time_s < keep.school.first_time_s) {
          keep.school.first_time_s = other.school.first_time_s;
          keep.school.first_ping = other.school.first_ping;
        }
        events.merged.push_back(other.school.id);
        open_.erase(open_.begin() + static_cast<std::ptrdiff_t>(near[k]));
        if (near[k] < into) --into;
      }
      Track& track = open_[into];
      if (track.last_ping_index != pings_) {  // its first region in this ping
        track.last_lo = region.lo;
        track.last_hi = region.hi;
        track.last_ping_index = pings_;
        track.last_origin = origin;
        track.last_samples = region.positions;
      } else {
        track.last_lo = glm::min(track.last_lo, region.lo);
        track.last_hi = glm::max(track.last_hi, region.hi);
        track.last_samples.insert(track.last_samples.end(), region.positions.begin(),
                                  region.positions.end());
      }
      if (std::find(events.opened.begin(), events.opened.end(), track.school.id) ==
              events.opened.end() &&
          std::find(events.grown.begin(), events.grown.end(), track.school.id) ==
              events.grown.end()) {
        events.grown.push_back(track.school.id);
      }
    }
    Track& track = open_[into];
    Sums& sums = track.sums;
    sums.volume += region.volume;
    sums.weighted_position += region.weighted_position;
    sums.weighted_intensity += region.weighted_intensity;
    sums.weighted_linear += region.weighted_linear;
    sums.has_db = db.has_value();
    sums.samples += region.samples;
    sums.lo = glm::min(sums.lo, region.lo);
    sums.hi = glm::max(sums.hi, region.hi);
    track.school.last_ping = scan.sequence;
    track.school.last_time_s = scan.timestamp_s;
    update(track);
  }
  // Merged ids that opened in this ping are not news.
  for (const std::uint64_t id : events.merged) {
    std::erase(events.opened, id);
    std::erase(events.grown, id);
  }

  // Schools this ping did not reach for close_after_pings pings close.
  for (std::size_t t = 0; t < open_.size();) {
    if (pings_ - open_[t].last_ping_index >= rule_.close_after_pings) {
      close(open_[t], events);
      open_.erase(open_.begin() + static_cast<std::ptrdiff_t>(t));
    } else {
      ++t;
    }
  }
  has_previous_ = true;
  previous_origin_ = origin;
  previous_normal_ = normal;
  return events;
}

SchoolEvents SchoolDetector::finish() {
  SchoolEvents events;
  for (Track& track : open_) close(track, events);
  open_.clear();
  return events;
}

void SchoolDetector::update(Track& track) {
  School& school = track.school;
  const Sums& sums = track.sums;
  school.samples = sums.samples;
  school.volume_m3 = sums.volume;
  school.bounds_min_m = sums.lo;
  school.bounds_max_m = sums.hi;
  if (sums.volume > 0.0) {
    school.centroid_m = sums.weighted_position / sums.volume;
    school.mean_intensity = sums.weighted_intensity / sums.volume;
    if (sums.has_db) {
      school.biomass_index = sums.weighted_linear;
      school.mean_db = 10.0 * std::log10(std::max(sums.weighted_linear / sums.volume, 1e-30));
    }
  } else {
    school.centroid_m = 0.5 * (sums.lo + sums.hi);
  }
}

void SchoolDetector::close(Track& track, SchoolEvents& events) {
  track.school.open = false;
  const glm::dvec3 size = track.sums.hi - track.sums.lo;
  const double length = std::max(size.x, size.y);
  if (length >= rule_.min_length_m && size.z >= rule_.min_height_m &&
      track.sums.volume >= rule_.min_volume_m3 && track.sums.volume > 0.0) {
    closed_.push_back(track.school);
    events.closed.push_back(track.school.id);
  } else {
    events.dropped.push_back(track.school.id);
  }
}

std::vector<School> SchoolDetector::schools() const {
  std::vector<School> all = closed_;
  for (const Track& track : open_) all.push_back(track.school);
  std::sort(all.begin(), all.end(), [](const School& a, const School& b) { return a.id < b.id; });
  return all;
}

}  // namespace echoslice::reconstruction
