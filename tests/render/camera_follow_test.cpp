// Follow mode (issue 22's criteria) over a 600-ping synthetic sonar loop fed ping by ping
// into a store the daemon's size, a frame per ping with the daemon's defaults: the newest
// ping's echoes always in view, the last 30 s of track filling at least half the limiting
// axis, and the picture moving less than 5 % of the view from frame to frame (but for the
// one cut from the first pings' face-on view to the side view). Positions on
// screen are worked out here from the cameras' matrices (camera.hpp, checked against glm by
// camera_test), over every visible cell corner, not the follower's own samples.

#include "echoslice/render/core/camera_follow.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <gtest/gtest.h>
#include <glm/geometric.hpp>

#include "echoslice/io/core/scan_bounds.hpp"
#include "echoslice/io/synthetic/synthetic_survey.hpp"
#include "echoslice/render/core/view_defaults.hpp"

namespace echoslice::render {
namespace {

constexpr double kAspect = 768.0 / 407.0;

glm::dvec2 on_screen(const glm::dmat4& clip, const glm::dvec3& p) {
  const glm::dvec4 c = clip * glm::dvec4(p, 1.0);
  EXPECT_GT(c.w, 0.0) << "a point behind the eye";
  return glm::dvec2(c.x, c.y) / c.w;  // normalised device coordinates, the view is [−1, 1]²
}

glm::dmat4 clip_of(const Camera& camera) {
  return projection_matrix(camera, kAspect, 1e-3, 1e6) * view_matrix(camera);
}

// The corners of the scans' cells that the transfer function does not make transparent:
// what a frame shows of them.
std::vector<glm::dvec3> visible_corners(const reconstruction::ScanStore& store,
                                        const std::vector<std::uint32_t>& layers,
                                        const TransferFunction& transfer) {
  std::vector<glm::dvec3> corners;
  for (const std::uint32_t layer : layers) {
    const reconstruction::StoredScan& scan = store.layer(layer);
    for (std::uint32_t j = 0; j < reconstruction::kCoverageGrid; ++j) {
      for (std::uint32_t i = 0; i < reconstruction::kCoverageGrid; ++i) {
        const float brightest =
            scan.intensities.cell_max[std::size_t{j} * reconstruction::kCoverageGrid + i];
        if (transfer.transparent_over(brightest, brightest)) continue;
        const io::Aabb box = io::geometry_bounds(scan.geometry, scan.width, scan.height,
                                                 reconstruction::coverage_cell(scan.valid, i, j),
                                                 glm::dmat4(1.0));
        if (box.empty()) continue;
        for (const double x : {box.min.x, box.max.x}) {
          for (const double y : {box.min.y, box.max.y}) {
            corners.push_back(glm::dvec3(scan.pose * glm::dvec4(x, y, 0.0, 1.0)));
          }
        }
      }
    }
  }
  return corners;
}

TEST(FollowMode, A600PingLoopKeepsTheNewestPingInViewAndMovesSmoothly) {
  io::SyntheticOptions options;
  options.pings = 600;
  options.track = io::SyntheticTrack::Loop;
  const io::SyntheticSurvey survey(options);
  reconstruction::ScanStore store(256);  // the daemon's default store.capacity
  std::optional<IntensityWindow> window_in_force;
  CameraFollower follower;
  std::optional<Camera> previous;
  double least_fill = 1.0, largest_step = 0.0, worst_outside = 0.0;
  std::uint32_t frames_with_newest_out = 0;
  for (std::uint32_t ping = 0; ping < survey.size(); ++ping) {
    store.insert(survey.scan(ping));
    RenderSettings settings;
    apply_data_defaults({}, 0.0, store, window_in_force, settings);
    const TransferFunction transfer = windowed(settings.transfer, settings.window);
    const FollowFraming framing = follow_framing(store, transfer, kFollowSeconds, kAspect);
    const Camera camera = follower.next(framing.camera, framing.content, kAspect);
    const glm::dmat4 clip = clip_of(camera);

    const std::vector<std::uint32_t> live = store.live_layers();
    const std::vector<glm::dvec3> newest = visible_corners(store, {live.back()}, transfer);
    bool newest_out = false;
    for (const glm::dvec3& p : newest) {
      const glm::dvec2 s = on_screen(clip, p);
      const double outside = std::max(std::abs(s.x), std::abs(s.y));
      worst_outside = std::max(worst_outside, outside);
      newest_out |= outside > 1.0;
    }
    frames_with_newest_out += newest_out;

    const std::vector<glm::dvec3> recent =
        visible_corners(store, recent_layers(store, live, kFollowSeconds), transfer);
    ASSERT_FALSE(recent.empty()) << "ping " << ping << ": nothing visible to frame";
    glm::dvec2 lo(std::numeric_limits<double>::infinity()), hi(-lo);
    for (const glm::dvec3& p : recent) {
      const glm::dvec2 s = glm::clamp(on_screen(clip, p), -1.0, 1.0);
      lo = glm::min(lo, s);
      hi = glm::max(hi, s);
    }
    // From the first 30 s on (before, the track is shorter than the window it is to fill).
    if (ping >= 45) least_fill = std::min(least_fill, 0.5 * std::max(hi.x - lo.x, hi.y - lo.y));

    // The first frame with kSheetScans in the window turns from the sheet's face-on view to
    // the side view, a cut by design; every other frame pans.
    const bool turns_to_the_side =
        recent_layers(store, live, kFollowSeconds).size() == kSheetScans;
    if (previous && !turns_to_the_side) {
      const glm::dmat4 before = clip_of(*previous);
      for (const glm::dvec3& p : recent) {
        const glm::dvec2 step = 0.5 * glm::abs(on_screen(clip, p) - on_screen(before, p));
        largest_step = std::max({largest_step, step.x, step.y});
      }
    }
    previous = camera;
  }
  EXPECT_EQ(frames_with_newest_out, 0u) << "farthest out: " << worst_outside << " of the view";
  EXPECT_GE(least_fill, 0.5) << "the last 30 s of track along the limiting axis";
  EXPECT_LT(largest_step, 0.05) << "the picture's largest move between frames";
  RecordProperty("least_fill", std::to_string(least_fill));
  RecordProperty("largest_step", std::to_string(largest_step));
  std::printf("follow: least fill %.3f, largest step %.4f of the view, newest ping within %.3f\n",
              least_fill, largest_step, worst_outside);
}

TEST(FollowMode, AJumpInTheFramingIsACutAndASmallOneIsLimited) {
  FramingContent content;
  content.points = {{-10, 100, -20}, {10, 100, -20}, {-10, 100, 0}, {10, 100, 0}};
  Camera framed;
  framed.eye = {0, 0, -10};
  framed.target = {0, 100, -10};
  CameraFollower follower;
  const Camera first = follower.next(framed, content, kAspect);
  EXPECT_EQ(first.eye, framed.eye) << "the first frame is the framing itself";
  // A pan of 1 m at 100 m: 0.8 % of the view's width, followed at once.
  Camera panned = framed;
  panned.eye.x += 1.0;
  panned.target.x += 1.0;
  EXPECT_EQ(follower.next(panned, content, kAspect).eye, panned.eye);
  // 10 m: 8.4 %, more than a step: the camera goes part of the way.
  Camera farther = panned;
  farther.eye.x += 10.0;
  farther.target.x += 10.0;
  const Camera part = follower.next(farther, content, kAspect);
  EXPECT_GT(part.eye.x, panned.eye.x + 1.0);
  EXPECT_LT(part.eye.x, farther.eye.x - 1.0);
  EXPECT_NEAR(view_motion(panned, part, content.points, kAspect), kFollowMaxStep, 1e-3);
  EXPECT_FALSE(follower.settled()) << "another frame is due to get there";
  Camera there = part;
  for (int frame = 0; frame < 3 && !follower.settled(); ++frame) {
    there = follower.next(farther, content, kAspect);
  }
  EXPECT_TRUE(follower.settled());
  EXPECT_EQ(there.eye, farther.eye);
  // 100 m: 84 %, beyond kFollowCutSteps steps: a cut.
  Camera elsewhere = farther;
  elsewhere.eye.x += 100.0;
  elsewhere.target.x += 100.0;
  EXPECT_EQ(follower.next(elsewhere, content, kAspect).eye, elsewhere.eye);
}

TEST(FollowAxes, TheFirstPingIsSeenFromTheSideOfItsHeading) {
  FramingContent content;
  content.modality = io::Modality::Sonar;
  content.scans = 1;
  content.normal = glm::normalize(glm::dvec3(1.0, 1.0, 0.1));  // heading north-east
  content.points = {{-50, 50, -100}, {50, -50, -100}, {0, 0, 0}};
  const ViewAxes axes = follow_axes(content);
  // Looking from the side: the view is horizontal-ish, across the heading, slightly down.
  EXPECT_NEAR(glm::dot(axes.forward, glm::normalize(glm::dvec3(1, 1, 0))), 0.0, 1e-9);
  EXPECT_LT(axes.forward.z, 0.0);
  // A long track weighs more than the heading.
  content.track = {0.0, 200.0, 0.0};
  const ViewAxes along_track = follow_axes(content);
  EXPECT_LT(std::abs(along_track.forward.y), 0.1);
}

}  // namespace
}  // namespace echoslice::render
