#pragma once
// Follow mode (docs/rendering.md, "Follow"): while a live sonar's pings arrive, the default
// camera frames the newest seconds of track, seen from its side, and moves there smoothly —
// never more than kFollowMaxStep of the view from one frame to the next, so the picture
// pans with the vessel instead of jumping as pings enter and leave the window.

#include <cstdint>
#include <optional>
#include <vector>

#include <glm/vec3.hpp>

#include "echoslice/reconstruction/scan_store.hpp"
#include "echoslice/render/core/camera.hpp"
#include "echoslice/render/core/framing.hpp"
#include "echoslice/render/core/transfer_function.hpp"

namespace echoslice::render {

// What follow mode keeps in view by default: the newest 30 s of track.
inline constexpr double kFollowSeconds = 30.0;
// The most a frame's picture moves from the previous frame's, as a fraction of the view.
inline constexpr double kFollowMaxStep = 0.04;
// A change of framing larger than this many steps is a cut (a new survey, a long gap, a
// jump in the track), made at once rather than as a long pan.
inline constexpr double kFollowCutSteps = 6.0;

// Whether frames follow: camera.follow = true always, false never, "auto" (none) for sonar
// while its scans arrive (a finished or paused survey is framed whole).
bool follows(const std::optional<bool>& follow, io::Modality modality, bool scans_arriving);

// Of `live` (the store's live layers, oldest first), those within `seconds` of the newest.
std::vector<std::uint32_t> recent_layers(const reconstruction::ScanStore& store,
                                         const std::vector<std::uint32_t>& live, double seconds);

// How far the picture moves between two cameras: the largest displacement on screen of any
// of `points`, as a fraction of the view's width (horizontally) or height (vertically).
double view_motion(const Camera& from, const Camera& to, const std::vector<glm::dvec3>& points,
                   double aspect);

// The camera from frame to frame: towards the framing of each frame's content, at most
// kFollowMaxStep of the view per frame (measured on the content's bounding box).
class CameraFollower {
 public:
  // The camera for this frame, given the one that frames `content` exactly.
  Camera next(const Camera& framed, const FramingContent& content, double aspect);
  // Forget the previous frame: the next camera is the framing itself.
  void reset() {
    current_.reset();
    settled_ = true;
  }
  const std::optional<Camera>& current() const { return current_; }
  // Whether the last camera was the framing itself; until then another frame is due even
  // when no scan arrives, so the view settles where the framing is.
  bool settled() const { return settled_; }

 private:
  std::optional<Camera> current_;
  bool settled_ = true;
};

// Follow mode's framing of the store's newest `seconds`: framing_content of recent_layers,
// fitted along follow_axes (framing.hpp) — or, while those are fewer than kSheetScans, seen
// face-on as framing_axes sees a sheet.
struct FollowFraming {
  FramingContent content;
  Camera camera;
};
FollowFraming follow_framing(const reconstruction::ScanStore& store,
                             const TransferFunction& transfer, double seconds, double aspect);

}  // namespace echoslice::render
