#pragma once
// Integrated measures (Paper D, D.5) and the colour scale: the outline bands' legend as a coloured
// curve along the transducer's track with the elapsed seconds at band boundaries, a depth axis at
// an edge of the bounding box with labelled 10 m ticks, and an optional horizontal 10 m grid. The
// geometry is GL-free; drawing is on the read-back frame with OpenImageIO (lines, and text in
// DejaVu Sans through FreeType).

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <glm/mat4x4.hpp>
#include <glm/vec3.hpp>

#include "echoslice/io/core/rgba_image.hpp"
#include "echoslice/io/core/scan_bounds.hpp"
#include "echoslice/io/core/scan_metadata.hpp"
#include "echoslice/reconstruction/school_detection.hpp"
#include "echoslice/render/core/transfer_function.hpp"

namespace echoslice::render {

// A fish school's label on the frame (reconstruction/school_detection.hpp): at the top of
// its bounds above its centroid, "#id  depth m  volume m³".
struct SchoolLabel {
  glm::dvec3 position{0.0};
  std::string text;
};
SchoolLabel school_label(const reconstruction::School& school);

struct MeasureSettings {
  bool legend = true;  // drawn with the outlines it explains (outline.enabled)
  // Drawn with the outlines too; filled by whoever detects schools (echosliced, `render`).
  std::vector<SchoolLabel> school_labels;
  bool depth_axis = false;
  bool grid = false;
  std::optional<double> grid_depth_m;  // metres below z = 0; none: the bounds' middle depth
};

inline constexpr double kGridSpacing_m = 10.0;
inline constexpr double kDepthTick_m = 10.0;

struct TrackPoint {
  glm::dvec3 position;  // world, the transducer (the scan's pose origin)
  double age_s = 0.0;   // seconds before the newest scan
};

// The band-boundary marks along the track (oldest to newest points): where the age is
// b · band_duration for b = 1 … bands, interpolated between the points around it, labelled
// with those seconds ("10 s").
struct LegendMark {
  glm::dvec3 position;
  double age_s = 0.0;
  std::string label;
};
std::vector<LegendMark> legend_marks(const std::vector<TrackPoint>& track, std::uint32_t bands,
                                     double band_duration_s);

// Ticks every 10 m of depth (−z) within the bounds along a vertical edge at (x, y).
struct DepthTick {
  glm::dvec3 position;
  double depth_m = 0.0;
  std::string label;  // "20 m"
};
std::vector<DepthTick> depth_ticks(const io::Aabb& bounds, double x, double y);

// Lines of constant x and of constant y, at multiples of 10 m, across the bounds' horizontal
// extent at depth `depth_m` (z = −depth).
struct Segment {
  glm::dvec3 from, to;
};
std::vector<Segment> grid_lines(const io::Aabb& bounds, double depth_m);

// The colour scale: the transfer function's strip over its window, the window's ends
// labelled in the data's units (dB where the stream says what its intensities are, else
// intensity), and a tick where the function stops being transparent. Drawn at the frame's
// bottom right.
struct ColourScale {
  std::vector<glm::dvec4> strip;  // straight RGBA at kColourScaleSamples intensities lo → hi
  double lo = 0.0;                // intensities at the strip's ends
  double hi = 1.0;
  std::optional<double> visible_from;  // the lowest intensity with opacity > 0, if in (lo, hi]
  std::optional<io::DbScale> db;
};
inline constexpr int kColourScaleSamples = 64;
// `transfer`: as the frame uses it (windowed over `window`).
ColourScale colour_scale(const TransferFunction& transfer, const IntensityWindow& window,
                         const std::optional<io::DbScale>& db);
// An intensity as the scale labels it: "-40 dB" (DbScale::db, nearest dB), else "0.35".
std::string colour_scale_label(const ColourScale& scale, double intensity);
// What the values are: "Sv dB", "TS dB", "amplitude dB", or "intensity".
std::string colour_scale_units(const std::optional<io::DbScale>& db);
// Where the strip lies in a width × height frame (pixels, row 0 at the top): x0, y0, x1, y1.
std::array<int, 4> colour_scale_strip_rect(std::uint32_t width, std::uint32_t height);

// What draw_measures needs about the frame: world → clip, the image size, the track and the
// outline bands (for the legend's colours).
struct MeasureFrame {
  glm::dmat4 world_to_clip{1.0};
  io::Aabb bounds;
  std::vector<TrackPoint> track;  // oldest first
  std::uint32_t bands = 5;
  double band_duration_s = 10.0;
  std::vector<glm::dvec3> band_colours;  // most recent first
  bool legend = false;
  bool depth_axis = false;
  std::optional<double> grid_depth_m;  // none: no grid
  std::optional<ColourScale> colour_scale;
  std::vector<SchoolLabel> school_labels;
};
// Draws into the image (row 0 at the top); returns false if the font cannot be loaded (the
// lines are drawn anyway).
bool draw_measures(io::RgbaImage& image, const MeasureFrame& frame);

// The font used for labels: DejaVu Sans from fonts-dejavu-core.
const char* measure_font_path();

}  // namespace echoslice::render
