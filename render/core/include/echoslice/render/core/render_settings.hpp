#pragma once
// What a frame is rendered with (docs/rendering.md gives the exact optical model).

#include <cstdint>
#include <optional>
#include <vector>

#include <glm/vec3.hpp>

#include "echoslice/render/core/camera.hpp"
#include "echoslice/render/core/measures.hpp"
#include "echoslice/render/core/occlusion_kernel.hpp"
#include "echoslice/render/core/shadow_transfer.hpp"
#include "echoslice/render/core/transfer_function.hpp"

namespace echoslice::render {

// How polygons of one plane that overlap are combined (Paper D, D.4.1).
enum class Compositing {
  AlphaBlend,  // newer over older (eq. 3)
  Overwrite,   // the newest polygon replaces older ones
};

// Multidirectional occlusion shading with chromatic shadows (docs/rendering.md, "Shading").
struct ShadowSettings {
  ShadowTransferFunction transfer = default_shadows();
  // The occlusion buffer has 1/divisor of the frame's pixels along each axis (shadows are
  // low-frequency; docs/performance.md measures the error against divisor 1).
  std::uint32_t buffer_divisor = 4;
  // Planes composited between two updates of the occlusion buffer; none: steps no deeper
  // than a grid texel is wide, within what the 9-point stencil blurs exactly, at most 16.
  std::optional<std::uint32_t> planes_per_step;
};

// Temporal outlines (Paper D, D.5; docs/rendering.md, "Temporal outlines"): image-space
// rings around what reaches `threshold`, thicker and brighter the more recent.
struct OutlineSettings {
  bool enabled = false;     // off until the legend that reads its colours lands (issue 5)
  double threshold = 0.75;  // intensity in [0, 1]; independent of the transfer function
  std::uint32_t bands = 5;
  double band_duration_s = 10.0;  // T = 1 − age / (bands · band_duration), clamped to [0, 1]
  double scale_px = 8.0;          // blur radius f(T) = scale · T pixels
  // Straight RGB per band, most recent first; empty: default_band_colours(bands).
  std::vector<glm::dvec3> band_colours;
};

// Most recent first: white, then yellow through orange and red to a dim purple — the most
// recent band has the highest contrast to a dark background.
std::vector<glm::dvec3> default_band_colours(std::uint32_t bands);

// How the samples at and below the sea bottom are drawn (docs/rendering.md, "Sea bottom";
// reconstruction/seabed.hpp). Whichever, they are never outline members.
enum class SeabedStyle : std::int32_t {
  Seabed = 0,  // the "seabed" preset: sand tones, lighter where the echo is stronger
  Echo = 1,    // as the transfer function colours the echo, like the water column
  Hidden = 2,  // left out: the water column alone
};

struct RenderSettings {
  std::uint32_t width = 768;
  std::uint32_t height = 407;
  std::optional<Camera> camera;  // none: default_camera(bounds of the live scans)
  glm::dvec3 background{0.0, 0.0, 0.0};
  // Distance between view-aligned planes (render.sample_spacing); none: from `planes`
  // (render.planes) across the bounds' depth, or else the data's own resolution.
  std::optional<double> sample_spacing_m;
  std::optional<std::uint32_t> planes;
  Compositing compositing = Compositing::AlphaBlend;
  std::uint32_t skip = 1;  // scan skipping k (with skip_tolerance_m: the largest span, 1 → 32)
  // Error-bounded skipping: pairs span as many scans as keep every skipped scan within this
  // distance of its interpolated position (render.skip_tolerance; none: a fixed k).
  std::optional<double> skip_tolerance_m;
  TransferFunction transfer = default_transfer_function();
  // The interval of intensities the transfer function's [0, 1] is laid over
  // (transfer_function.hpp: windowed); [0, 1], the default, leaves it as it is.
  IntensityWindow window;
  Light light;  // light.enabled = false: unshaded
  ShadowSettings shadows;
  OutlineSettings outlines;
  MeasureSettings measures;  // the legend is drawn with the outlines
  // The transfer function's colour scale at the bottom right (measures.hpp); its units are
  // the newest live scan's (io::ScanMetadata::db).
  bool colour_scale = false;
  SeabedStyle seabed_style = SeabedStyle::Seabed;
  // What the frame-time budget trades for time (frame_quality.hpp); none and 1 render the
  // settings above exactly. At most max_planes planes across the bounds' depth (the spacing
  // widened to fit); the volume rendered at render_scale of width × height and scaled up to
  // it (bilinear), the measures drawn at the full size.
  std::optional<std::uint32_t> max_planes;
  double render_scale = 1.0;
};

// The pixels the volume is rendered at: width × height at render_scale, at least 1 × 1.
std::uint32_t render_width(const RenderSettings& settings);
std::uint32_t render_height(const RenderSettings& settings);

struct FrameStats {
  std::uint32_t planes = 0;
  double plane_spacing_m = 0.0;
  std::uint32_t hexahedra = 0;              // drawn
  std::uint32_t transparent_hexahedra = 0;  // culled by the transfer function
  std::uint32_t prisms = 0;
  std::uint32_t unsplit_intersections = 0;
  std::uint32_t plane_hexahedron_pairs = 0;  // geometry-shader invocations
  std::uint32_t shadow_steps = 0;            // occlusion-buffer updates (0: unshaded)
  std::uint32_t planes_per_step = 0;
  std::uint32_t shadow_grid_width = 0;  // occlusion grid, texels
  std::uint32_t shadow_grid_height = 0;
  // Drawn hexahedra whose faces differ in geometry, size or valid extent (a range change,
  // say): the frame used the slice variant that samples both faces (docs/rendering.md,
  // Sampling).
  std::uint32_t mixed_face_hexahedra = 0;
  std::uint32_t configured_planes = 0;  // the planes without the budget's max_planes
};

}  // namespace echoslice::render
