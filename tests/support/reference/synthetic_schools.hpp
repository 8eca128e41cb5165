#pragma once
// The analytic schools of a synthetic sonar survey (ground_truth.toml, read with toml++), and
// their above-threshold volume inside the swath, integrated on a 0.25 m grid — independently
// of the school detector's slabs and of the renderer — for the school and outline tests.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <set>
#include <vector>

#include <toml++/toml.h>
#include <glm/geometric.hpp>
#include <glm/mat4x4.hpp>

#include "echoslice/io/core/scan.hpp"
#include "echoslice/io/synthetic/synthetic_survey.hpp"

namespace echoslice::testing {

struct TruthSchool {
  glm::dvec3 centre_m;  // at start_time_s
  glm::dvec3 semi_axes_m;
  glm::dvec3 drift_m_per_s;
  double largest_semi_axis_m() const {
    return std::max({semi_axes_m.x, semi_axes_m.y, semi_axes_m.z});
  }
};

inline glm::dvec3 vec3_of(const toml::table& table, const char* key) {
  const toml::array& a = *table[key].as_array();
  return {a[0].value<double>().value(), a[1].value<double>().value(), a[2].value<double>().value()};
}

inline std::vector<TruthSchool> truth_schools(const io::SyntheticSurvey& survey,
                                              double& start_time_s) {
  const toml::table truth = toml::parse(survey.ground_truth_toml());
  start_time_s = truth["start_time_s"].value<double>().value_or(1700000000.0);
  std::vector<TruthSchool> out;
  if (const toml::array* schools = truth["school"].as_array()) {
    for (const toml::node& node : *schools) {
      const toml::table& t = *node.as_table();
      out.push_back(
          {vec3_of(t, "centre_m"), vec3_of(t, "semi_axes_m"), vec3_of(t, "drift_m_per_s")});
    }
  }
  return out;
}

// The scans as the store keeps them: valid extent after the near-field cut, seabed rows.
struct StoredPing {
  io::Scan scan;
  io::PixelRect valid;
  std::vector<float> seabed_rows;
  double near_field_m = 0.0;
};

// The analytic above-threshold volume of one school inside the swath, and its centroid: a
// 0.25 m grid over the school's ellipsoid around the pass, each point counted once when the
// density reaches the threshold (schools only: not in the seabed) and it lies ahead of one
// ping's plane and behind the next one's (normals point forward), inside the later ping's fan
// beyond its near field.
struct TruthVolume {
  double volume_m3 = 0.0;
  glm::dvec3 centroid_m{0.0};
  double largest_semi_axis_m = 0.0;
  std::vector<glm::dvec3> points;  // the grid points counted
};

inline TruthVolume truth_volume(const io::SyntheticSurvey& survey,
                                const std::vector<StoredPing>& pings, const TruthSchool& school,
                                double start_time_s, double threshold) {
  // Where the school is while the pings near it pass (its drift is under 0.3 m/s).
  const double mid_time = pings[pings.size() / 2].scan.timestamp_s;
  const double extent = school.largest_semi_axis_m() +
                        0.3 * (pings.back().scan.timestamp_s - pings.front().scan.timestamp_s);
  const double step = 0.25;
  TruthVolume out;
  const glm::dvec3 c = school.centre_m + school.drift_m_per_s * (mid_time - start_time_s);
  std::vector<glm::dvec3> origins, normals;
  for (const StoredPing& p : pings) {
    origins.emplace_back(p.scan.pose[3]);
    normals.push_back(glm::normalize(glm::dvec3(p.scan.pose[2])));
  }
  for (double x = c.x - extent; x <= c.x + extent; x += step) {
    for (double y = c.y - extent; y <= c.y + extent; y += step) {
      for (double z = c.z - school.semi_axes_m.z; z <= c.z + school.semi_axes_m.z; z += step) {
        const glm::dvec3 p(x, y, z);
        for (std::size_t i = 1; i < pings.size(); ++i) {
          const double before = glm::dot(normals[i - 1], p - origins[i - 1]);
          const double after = glm::dot(normals[i], p - origins[i]);
          if (before < 0.0 || after > 0.0) continue;  // not ahead of i − 1 and behind i
          const StoredPing& ping = pings[i];
          const glm::dvec3 local(glm::inverse(ping.scan.pose) * glm::dvec4(p, 1.0));
          const auto& fan = std::get<io::FanGeometry>(ping.scan.geometry);
          const double rho = std::hypot(local.x, local.y);
          const double phi = std::atan2(local.x, local.y) * 180.0 / M_PI;
          const auto edges = io::fan_edge_angles_deg(fan);
          if (rho < fan.range_start_m + ping.near_field_m || rho > fan.range_stop_m ||
              phi < edges[0] || phi > edges[1]) {
            break;
          }
          const double t = ping.scan.timestamp_s;
          const io::SyntheticRegion region = survey.region(p, t);
          if (region == io::SyntheticRegion::School && survey.density(p, t) >= threshold) {
            out.volume_m3 += step * step * step;
            out.centroid_m += step * step * step * p;
            out.points.push_back(p);
          }
          break;
        }
      }
    }
  }
  if (out.volume_m3 > 0.0) out.centroid_m /= out.volume_m3;
  out.largest_semi_axis_m = school.largest_semi_axis_m();
  return out;
}

// Analytic schools whose above-threshold parts come within about `distance` of each other are one
// school to any detector (the synthetic scenes place them along the track, and on a turning
// track their ellipsoids can touch): their volumes and centroids are pooled, and the largest
// semi-axis is the pool's. A point may lie in two schools' grids: it is counted once.
inline std::vector<TruthVolume> pooled(std::vector<TruthVolume> schools, double distance) {
  // On 0.5 m cells: two schools touch when a boundary cell of one lies within `distance` of a
  // boundary cell of the other (cell centres; 0.5 m is the grid's resolution here).
  constexpr double kCell = 0.5;
  using Cell = std::array<long, 3>;
  const auto boundary = [&](const TruthVolume& a) {
    std::set<Cell> occupied;
    for (const glm::dvec3& p : a.points) {
      occupied.insert({std::lround(std::floor(p.x / kCell)), std::lround(std::floor(p.y / kCell)),
                       std::lround(std::floor(p.z / kCell))});
    }
    std::vector<glm::dvec3> out;
    for (const Cell& c : occupied) {
      const bool inner =
          occupied.contains({c[0] - 1, c[1], c[2]}) && occupied.contains({c[0] + 1, c[1], c[2]}) &&
          occupied.contains({c[0], c[1] - 1, c[2]}) && occupied.contains({c[0], c[1] + 1, c[2]}) &&
          occupied.contains({c[0], c[1], c[2] - 1}) && occupied.contains({c[0], c[1], c[2] + 1});
      if (!inner) {
        out.push_back((glm::dvec3(static_cast<double>(c[0]), static_cast<double>(c[1]),
                                  static_cast<double>(c[2])) +
                       0.5) *
                      kCell);
      }
    }
    return out;
  };
  const auto near = [&](const TruthVolume& a, const TruthVolume& b) {
    const std::vector<glm::dvec3> edge_a = boundary(a), edge_b = boundary(b);
    const double d2 = distance * distance;
    for (const glm::dvec3& p : edge_a) {
      for (const glm::dvec3& q : edge_b) {
        const glm::dvec3 d = p - q;
        if (glm::dot(d, d) <= d2) return true;
      }
    }
    return false;
  };
  for (bool merged = true; merged;) {
    merged = false;
    for (std::size_t i = 0; i < schools.size() && !merged; ++i) {
      for (std::size_t j = i + 1; j < schools.size() && !merged; ++j) {
        if (schools[i].points.empty() || schools[j].points.empty() ||
            !near(schools[i], schools[j])) {
          continue;
        }
        TruthVolume& a = schools[i];
        const TruthVolume& b = schools[j];
        std::fprintf(stderr, "  schools at (%.0f, %.0f, %.0f) and (%.0f, %.0f, %.0f) touch: one\n",
                     a.centroid_m.x, a.centroid_m.y, a.centroid_m.z, b.centroid_m.x, b.centroid_m.y,
                     b.centroid_m.z);
        a.centroid_m =
            (a.centroid_m * a.volume_m3 + b.centroid_m * b.volume_m3) / (a.volume_m3 + b.volume_m3);
        a.volume_m3 += b.volume_m3;
        a.largest_semi_axis_m = std::max(a.largest_semi_axis_m, b.largest_semi_axis_m);
        a.points.insert(a.points.end(), b.points.begin(), b.points.end());
        schools.erase(schools.begin() + static_cast<std::ptrdiff_t>(j));
        merged = true;
      }
    }
  }
  return schools;
}

}  // namespace echoslice::testing
