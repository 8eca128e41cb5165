#pragma once
// The default camera (docs/rendering.md, "Framing"): what is to be in view — the corners of
// the live scans' cells that the transfer function does not make transparent — seen from a
// direction that suits the data, as close as keeps it all inside the view with a margin.
//   a thin sheet (a few scans): face-on;
//   sonar: from the side of the track, slightly above, so the track (and the time legend
//     along it) runs left to right;
//   ultrasound: along the probe's beam, slightly tilted, its longest extent across the view.

#include <cstdint>
#include <optional>
#include <vector>

#include <glm/vec3.hpp>

#include "echoslice/io/core/scan_metadata.hpp"
#include "echoslice/reconstruction/scan_store.hpp"
#include "echoslice/render/core/camera.hpp"
#include "echoslice/render/core/transfer_function.hpp"

namespace echoslice::render {

struct FramingContent {
  io::Modality modality = io::Modality::Unknown;  // the newest scan's
  std::uint32_t scans = 0;
  std::vector<glm::dvec3> points;  // world: what must be in view
  glm::dvec3 track{0.0};           // newest scan's origin − oldest's
  glm::dvec3 beam{0.0};            // mean of the scans' image +y (range, depth) in world
  glm::dvec3 normal{0.0};          // mean of the scans' plane normals (sign-aligned)
};

// Scans fewer than this are a sheet, seen face-on.
inline constexpr std::uint32_t kSheetScans = 20;
// The content fills this fraction of the view along its limiting axis.
inline constexpr double kFramingFill = 0.9;

// `live`: the store's live layers, oldest first. Cells whose brightest intensity the
// transfer function makes transparent are left out (all cells if every one is).
FramingContent framing_content(const reconstruction::ScanStore& store,
                               const std::vector<std::uint32_t>& live,
                               const TransferFunction& transfer);

// The view direction and up for the content (unit vectors, orthogonal).
struct ViewAxes {
  glm::dvec3 forward{0.0, 1.0, 0.0};
  glm::dvec3 up{0.0, 0.0, 1.0};
};
ViewAxes framing_axes(const FramingContent& content);
// Follow mode's axes (camera_follow.hpp): the sonar side view at any number of scans, the
// track's direction blended from the scans' mean normal (their heading) while the track is
// short, so that the first pings and the hundredth are seen alike, without a turn between.
ViewAxes follow_axes(const FramingContent& content);
// Below this length of track (m) the heading weighs as much as the track in follow_axes.
inline constexpr double kFollowHeadingTrack_m = 5.0;

// The closest perspective camera looking along `axes` (fov: vertical, degrees) that keeps
// every point within kFramingFill of the view, centred along both axes.
Camera fit_camera(const std::vector<glm::dvec3>& points, const ViewAxes& axes, double aspect,
                  double vertical_fov_deg = 35.0);

// fit_camera(content.points, framing_axes(content), aspect); an empty content gives
// default_camera of an empty box.
Camera framed_camera(const FramingContent& content, double aspect);

}  // namespace echoslice::render
