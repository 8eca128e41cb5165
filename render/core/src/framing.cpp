#include "echoslice/render/core/framing.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/vec2.hpp>

#include "echoslice/io/core/assert.hpp"
#include "echoslice/io/core/scan_bounds.hpp"

namespace echoslice::render {

namespace {

constexpr double kDegree = std::numbers::pi / 180.0;
// Tilts that show depth: sonar seen from above the horizontal, ultrasound off its beam.
constexpr double kSonarElevationDeg = 25.0;
constexpr double kUltrasoundTiltDeg = 20.0;
const glm::dvec3 kWorldUp(0.0, 0.0, 1.0);

glm::dvec3 normalised_or(const glm::dvec3& v, const glm::dvec3& fallback) {
  const double length = glm::length(v);
  return length > 1e-12 ? v / length : fallback;
}

glm::dvec3 point_of(const glm::dmat4& pose, const glm::dvec3& image) {
  return glm::dvec3(pose * glm::dvec4(image, 1.0));
}

// The points' dominant direction within the plane ⟂ `forward` (2D principal axis).
glm::dvec3 principal_axis(const std::vector<glm::dvec3>& points, const glm::dvec3& forward,
                          const glm::dvec3& fallback) {
  const glm::dvec3 a = normalised_or(glm::cross(forward, fallback), glm::dvec3(1.0, 0.0, 0.0));
  const glm::dvec3 b = glm::cross(a, forward);
  glm::dvec2 mean(0.0);
  for (const glm::dvec3& p : points) mean += glm::dvec2(glm::dot(p, a), glm::dot(p, b));
  mean /= std::max<double>(1.0, static_cast<double>(points.size()));
  double saa = 0.0, sab = 0.0, sbb = 0.0;
  for (const glm::dvec3& p : points) {
    const glm::dvec2 d = glm::dvec2(glm::dot(p, a), glm::dot(p, b)) - mean;
    saa += d.x * d.x;
    sab += d.x * d.y;
    sbb += d.y * d.y;
  }
  const double angle = 0.5 * std::atan2(2.0 * sab, saa - sbb);
  return std::cos(angle) * a + std::sin(angle) * b;
}

// Up for a view along `forward`: world up where it is not along the view, else `fallback`.
glm::dvec3 up_for(const glm::dvec3& forward, const glm::dvec3& preferred,
                  const glm::dvec3& fallback) {
  glm::dvec3 up = preferred - forward * glm::dot(preferred, forward);
  if (glm::length(up) < 0.2) up = fallback - forward * glm::dot(fallback, forward);
  return normalised_or(up, glm::dvec3(0.0, 0.0, 1.0));
}

// The content's longest horizontal extent: the way a stationary vessel's scans lie.
glm::dvec3 longest_horizontal_extent(const FramingContent& content) {
  glm::dvec3 along = principal_axis(content.points, kWorldUp, glm::dvec3(0.0, 1.0, 0.0));
  along.z = 0.0;
  return along;
}

// Sonar's view: from the side of `along` (horizontal), slightly above, `along` running left
// to right.
ViewAxes side_view(const glm::dvec3& along_horizontal) {
  const glm::dvec3 along = normalised_or(along_horizontal, glm::dvec3(1.0, 0.0, 0.0));
  const glm::dvec3 side = glm::cross(kWorldUp, along);  // right = side × up = along
  const double elevation = kSonarElevationDeg * kDegree;
  ViewAxes axes;
  axes.forward = glm::normalize(std::cos(elevation) * side - std::sin(elevation) * kWorldUp);
  axes.up = up_for(axes.forward, kWorldUp, glm::dvec3(0.0, 1.0, 0.0));
  return axes;
}

}  // namespace

FramingContent framing_content(const reconstruction::ScanStore& store,
                               const std::vector<std::uint32_t>& live,
                               const TransferFunction& transfer) {
  FramingContent content;
  content.scans = static_cast<std::uint32_t>(live.size());
  if (live.empty()) return content;
  const reconstruction::StoredScan& oldest = store.layer(live.front());
  const reconstruction::StoredScan& newest = store.layer(live.back());
  content.modality = newest.metadata.modality;
  content.track = glm::dvec3(newest.pose[3]) - glm::dvec3(oldest.pose[3]);
  const glm::dvec3 reference_normal = glm::normalize(glm::dvec3(newest.pose[2]));
  for (const std::uint32_t layer : live) {
    const reconstruction::StoredScan& scan = store.layer(layer);
    content.beam += normalised_or(glm::dvec3(scan.pose[1]), glm::dvec3(0.0));
    const glm::dvec3 normal = normalised_or(glm::dvec3(scan.pose[2]), reference_normal);
    content.normal += glm::dot(normal, reference_normal) < 0.0 ? -normal : normal;
  }
  // Cells' image-plane boxes, their four corners under the pose: of the visible cells only
  // (the box of a fan's cell is the costly part, and most of a water column is transparent),
  // of every cell where none is visible.
  const auto add_corners = [&](bool only_visible) {
    for (const std::uint32_t layer : live) {
      const reconstruction::StoredScan& scan = store.layer(layer);
      for (std::uint32_t j = 0; j < reconstruction::kCoverageGrid; ++j) {
        for (std::uint32_t i = 0; i < reconstruction::kCoverageGrid; ++i) {
          const float brightest =
              scan.intensities.cell_max[std::size_t{j} * reconstruction::kCoverageGrid + i];
          if (only_visible && transfer.transparent_over(brightest, brightest)) continue;
          const io::PixelRect cell = reconstruction::coverage_cell(scan.valid, i, j);
          if (cell.width == 0 || cell.height == 0) continue;
          const io::Aabb box =
              io::geometry_bounds(scan.geometry, scan.width, scan.height, cell, glm::dmat4(1.0));
          if (box.empty()) continue;
          for (const double x : {box.min.x, box.max.x}) {
            for (const double y : {box.min.y, box.max.y}) {
              content.points.push_back(point_of(scan.pose, {x, y, 0.0}));
            }
          }
        }
      }
    }
  };
  add_corners(true);
  if (content.points.empty()) add_corners(false);
  content.beam = normalised_or(content.beam, glm::dvec3(0.0, 0.0, -1.0));
  content.normal = normalised_or(content.normal, glm::dvec3(1.0, 0.0, 0.0));
  return content;
}

ViewAxes framing_axes(const FramingContent& content) {
  ViewAxes axes;
  const bool ultrasound = content.modality == io::Modality::Ultrasound;
  // The image's "up" on the screen: towards the transducer (−beam), unless the world's up
  // is meaningful (sonar: z is up).
  const glm::dvec3 towards_transducer = -content.beam;
  if (content.scans < kSheetScans) {
    // Face-on. The eye on the side the track came from (looking along the vessel's way),
    // else the normal as it points.
    glm::dvec3 forward = content.normal;
    if (glm::dot(forward, content.track) < 0.0) forward = -forward;
    axes.forward = forward;
    axes.up = ultrasound ? up_for(forward, towards_transducer, kWorldUp)
                         : up_for(forward, kWorldUp, towards_transducer);
    return axes;
  }
  if (ultrasound) {
    // Along the beam, the longest extent across; tilted about that axis so depth shows.
    const glm::dvec3 beam = content.beam;
    glm::dvec3 across = principal_axis(content.points, beam, content.normal);
    if (glm::dot(across, content.track) < 0.0) across = -across;
    const glm::dvec3 up0 = glm::normalize(glm::cross(across, beam));
    const double tilt = kUltrasoundTiltDeg * kDegree;
    axes.forward = glm::normalize(std::cos(tilt) * beam - std::sin(tilt) * up0);
    axes.up = glm::normalize(glm::cross(across, axes.forward));
    return axes;
  }
  // Sonar: the track left to right; a stationary vessel: the content's longest horizontal
  // extent instead.
  glm::dvec3 along(content.track.x, content.track.y, 0.0);
  if (glm::length(along) < 1e-9) along = longest_horizontal_extent(content);
  return side_view(along);
}

ViewAxes follow_axes(const FramingContent& content) {
  const glm::dvec3 track(content.track.x, content.track.y, 0.0);
  glm::dvec3 heading = normalised_or(glm::dvec3(content.normal.x, content.normal.y, 0.0),
                                     glm::dvec3(0.0));
  if (glm::dot(heading, track) < 0.0) heading = -heading;  // a normal pointing astern
  // Continuous in the track's length: the heading at the first ping, the track once it is
  // much longer than kFollowHeadingTrack_m.
  glm::dvec3 along = kFollowHeadingTrack_m * heading + track;
  if (glm::length(along) < 1e-9) along = longest_horizontal_extent(content);
  return side_view(along);
}

Camera fit_camera(const std::vector<glm::dvec3>& points, const ViewAxes& axes, double aspect,
                  double vertical_fov_deg) {
  ECHOSLICE_ASSERT(!points.empty() && aspect > 0.0, "a framing needs points and an aspect");
  const glm::dvec3 f = glm::normalize(axes.forward);
  const glm::dvec3 r = glm::normalize(glm::cross(f, axes.up));
  const glm::dvec3 u = glm::cross(r, f);
  const double tan_y = kFramingFill * std::tan(vertical_fov_deg * kDegree / 2.0);
  const double tan_x = tan_y * aspect;
  // A point p is inside the margin when |r·(p − e)| ≤ tan_x · f·(p − e), and alike for u.
  // Per axis the two sides bound the eye's coordinates linearly: with a = r·p − tan_x f·p,
  // b = r·p + tan_x f·p, the eye needs r·e − tan_x f·e ≥ max a and r·e + tan_x f·e ≤ min b;
  // both tight is the closest eye for that axis. The axis that needs the eye farther back
  // limits; the other is centred.
  constexpr double kInf = std::numeric_limits<double>::infinity();
  double max_a = -kInf, min_b = kInf, max_c = -kInf, min_d = kInf, nearest = kInf;
  for (const glm::dvec3& p : points) {
    const double x = glm::dot(r, p), y = glm::dot(u, p), z = glm::dot(f, p);
    max_a = std::max(max_a, x - tan_x * z);
    min_b = std::min(min_b, x + tan_x * z);
    max_c = std::max(max_c, y - tan_y * z);
    min_d = std::min(min_d, y + tan_y * z);
    nearest = std::min(nearest, z);
  }
  double ex = 0.5 * (max_a + min_b);
  double ey = 0.5 * (max_c + min_d);
  const double ez_x = (min_b - max_a) / (2.0 * tan_x);
  const double ez_y = (min_d - max_c) / (2.0 * tan_y);
  // Never inside the content: a single point (or a line seen end-on) has no extent.
  const double ez = std::min({ez_x, ez_y, nearest - 1e-3});
  // The other axis has room to spare: centred on the screen, where the extremes' depths
  // differ, means equal tangents on both sides — the eye's coordinate where the largest and
  // the smallest of (p − e)/(depth) sum to 0, which decreases as it grows (bisection).
  const auto centred = [&](const glm::dvec3& axis, double lo, double hi) {
    // Each point's coordinate along the axis and depth, once (the bisection asks 40 times).
    std::vector<glm::dvec2> along_and_depth;
    along_and_depth.reserve(points.size());
    for (const glm::dvec3& p : points) {
      along_and_depth.emplace_back(glm::dot(axis, p), glm::dot(f, p) - ez);
    }
    const auto imbalance = [&](double e) {
      double most = -kInf, least = kInf;
      for (const glm::dvec2& q : along_and_depth) {
        const double t = (q.x - e) / q.y;
        most = std::max(most, t);
        least = std::min(least, t);
      }
      return most + least;
    };
    for (int i = 0; i < 40; ++i) {  // 2⁻⁴⁰ of the extent: far below a pixel
      const double mid = 0.5 * (lo + hi);
      (imbalance(mid) > 0.0 ? lo : hi) = mid;
    }
    return 0.5 * (lo + hi);
  };
  double lo_x = kInf, hi_x = -kInf, lo_y = kInf, hi_y = -kInf;
  for (const glm::dvec3& p : points) {
    lo_x = std::min(lo_x, glm::dot(r, p));
    hi_x = std::max(hi_x, glm::dot(r, p));
    lo_y = std::min(lo_y, glm::dot(u, p));
    hi_y = std::max(hi_y, glm::dot(u, p));
  }
  if (ez < ez_x) ex = centred(r, lo_x, hi_x);
  if (ez < ez_y) ey = centred(u, lo_y, hi_y);
  Camera camera;
  camera.vertical_fov_deg = vertical_fov_deg;
  camera.eye = ex * r + ey * u + ez * f;
  double mean_depth = 0.0;
  for (const glm::dvec3& p : points) mean_depth += glm::dot(f, p) - ez;
  mean_depth /= static_cast<double>(points.size());
  camera.target = camera.eye + f * std::max(mean_depth, 1e-3);
  camera.up = u;
  return camera;
}

Camera framed_camera(const FramingContent& content, double aspect) {
  if (content.points.empty()) return default_camera(io::Aabb{}, aspect);
  return fit_camera(content.points, framing_axes(content), aspect);
}

}  // namespace echoslice::render
