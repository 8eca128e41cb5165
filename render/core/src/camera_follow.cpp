#include "echoslice/render/core/camera_follow.hpp"

#include <algorithm>
#include <cmath>

#include <glm/geometric.hpp>
#include <glm/mat4x4.hpp>

namespace echoslice::render {

namespace {

// Enough of the content's points to measure a motion by: a stride through them.
constexpr std::size_t kMotionSamples = 96;

std::vector<glm::dvec3> motion_samples(const std::vector<glm::dvec3>& points) {
  if (points.size() <= kMotionSamples) return points;
  std::vector<glm::dvec3> samples;
  samples.reserve(kMotionSamples + 1);
  const double stride = static_cast<double>(points.size() - 1) / (kMotionSamples - 1);
  for (std::size_t i = 0; i < kMotionSamples; ++i) {
    samples.push_back(points[static_cast<std::size_t>(std::lround(static_cast<double>(i) * stride))]);
  }
  return samples;
}

Camera between(const Camera& a, const Camera& b, double t) {
  Camera c = b;
  c.eye = a.eye + t * (b.eye - a.eye);
  c.target = a.target + t * (b.target - a.target);
  const glm::dvec3 up = a.up + t * (b.up - a.up);
  c.up = glm::length(up) > 1e-9 ? glm::normalize(up) : b.up;
  c.vertical_fov_deg = a.vertical_fov_deg + t * (b.vertical_fov_deg - a.vertical_fov_deg);
  return c;
}

}  // namespace

bool follows(const std::optional<bool>& follow, io::Modality modality, bool scans_arriving) {
  if (follow) return *follow;
  return modality == io::Modality::Sonar && scans_arriving;
}

std::vector<std::uint32_t> recent_layers(const reconstruction::ScanStore& store,
                                         const std::vector<std::uint32_t>& live, double seconds) {
  if (live.empty()) return {};
  const double newest = store.layer(live.back()).timestamp_s;
  // Oldest first, times increasing: the first within the window starts the rest.
  const auto first = std::find_if(live.begin(), live.end(), [&](std::uint32_t layer) {
    return store.layer(layer).timestamp_s >= newest - seconds;
  });
  return {first, live.end()};
}

double view_motion(const Camera& from, const Camera& to, const std::vector<glm::dvec3>& points,
                   double aspect) {
  // x and y of normalised device coordinates do not depend on the depth range.
  const glm::dmat4 a = projection_matrix(from, aspect, 0.01, 1e6) * view_matrix(from);
  const glm::dmat4 b = projection_matrix(to, aspect, 0.01, 1e6) * view_matrix(to);
  double most = 0.0;
  for (const glm::dvec3& p : points) {
    const glm::dvec4 ca = a * glm::dvec4(p, 1.0);
    const glm::dvec4 cb = b * glm::dvec4(p, 1.0);
    if (ca.w <= 0.0 || cb.w <= 0.0) return 1.0;  // behind an eye: as far as it gets
    // NDC spans 2 per axis: half a difference is a fraction of the view.
    most = std::max({most, 0.5 * std::abs(ca.x / ca.w - cb.x / cb.w),
                     0.5 * std::abs(ca.y / ca.w - cb.y / cb.w)});
  }
  return most;
}

Camera CameraFollower::next(const Camera& framed, const FramingContent& content, double aspect) {
  settled_ = true;
  if (!current_ || content.points.empty()) {
    current_ = framed;
    return framed;
  }
  const std::vector<glm::dvec3> samples = motion_samples(content.points);
  const double motion = view_motion(*current_, framed, samples, aspect);
  if (motion <= kFollowMaxStep || motion > kFollowCutSteps * kFollowMaxStep) {
    current_ = framed;
    return framed;
  }
  settled_ = false;
  // The farthest point along the way from the current camera to the framing that moves the
  // picture at most one step (the motion grows with the way: bisection).
  double lo = 0.0, hi = 1.0;
  for (int i = 0; i < 12; ++i) {
    const double mid = 0.5 * (lo + hi);
    (view_motion(*current_, between(*current_, framed, mid), samples, aspect) <= kFollowMaxStep
         ? lo
         : hi) = mid;
  }
  current_ = between(*current_, framed, lo);
  return *current_;
}

FollowFraming follow_framing(const reconstruction::ScanStore& store,
                             const TransferFunction& transfer, double seconds, double aspect) {
  FollowFraming framing;
  framing.content = framing_content(store, recent_layers(store, store.live_layers(), seconds),
                                    transfer);
  // A sheet (the first pings) face-on, as without follow mode: seen from the track's side
  // a fan is edge-on, a line. From kSheetScans on, the side view (one cut between the two).
  framing.camera =
      framing.content.points.empty() ? framed_camera(framing.content, aspect)
      : framing.content.scans < kSheetScans
          ? fit_camera(framing.content.points, framing_axes(framing.content), aspect)
          : fit_camera(framing.content.points, follow_axes(framing.content), aspect);
  return framing;
}

}  // namespace echoslice::render
