#include "echoslice/render/core/measures.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>
#include <fmt/format.h>
#include <glm/geometric.hpp>

namespace echoslice::render {

namespace {

constexpr double kLabelSpacing_px = 15.0;
constexpr int kFontSize_px = 13;

std::string seconds_label(double s) { return fmt::format("{:g} s", s); }

// World point → image pixel (row 0 at the top); none behind the eye.
std::optional<glm::dvec2> to_pixel(const glm::dmat4& world_to_clip, const glm::dvec3& p,
                                   const io::RgbaImage& image) {
  const glm::dvec4 clip = world_to_clip * glm::dvec4(p, 1.0);
  if (!(clip.w > 1e-9)) return std::nullopt;
  return glm::dvec2((clip.x / clip.w + 1.0) * 0.5 * image.width,
                    (1.0 - clip.y / clip.w) * 0.5 * image.height);
}

bool reasonable(const glm::dvec2& p) { return std::abs(p.x) < 1e6 && std::abs(p.y) < 1e6; }

// Liang–Barsky: the part of segment a–b inside [0, w − 1] × [0, h − 1], if any (drawing
// routines are then given only pixels that exist).
std::optional<std::pair<glm::dvec2, glm::dvec2>> clip(glm::dvec2 a, glm::dvec2 b, double w,
                                                      double h) {
  double t0 = 0.0, t1 = 1.0;
  const glm::dvec2 d = b - a;
  const double p[4] = {-d.x, d.x, -d.y, d.y};
  const double q[4] = {a.x, w - 1.0 - a.x, a.y, h - 1.0 - a.y};
  for (int i = 0; i < 4; ++i) {
    if (p[i] == 0.0) {
      if (q[i] < 0.0) return std::nullopt;
      continue;
    }
    const double t = q[i] / p[i];
    if (p[i] < 0.0) {
      t0 = std::max(t0, t);
    } else {
      t1 = std::min(t1, t);
    }
    if (t0 > t1) return std::nullopt;
  }
  return std::pair{a + t0 * d, a + t1 * d};
}

void line(OIIO::ImageBuf& buffer, glm::dvec2 a, glm::dvec2 b, const std::array<float, 4>& colour,
          int width) {
  if (!reasonable(a) || !reasonable(b)) return;
  const double w = buffer.spec().width, h = buffer.spec().height;
  // Thicker lines as parallel one-pixel lines, offset across the line's main direction.
  const bool steep = std::abs(b.y - a.y) > std::abs(b.x - a.x);
  for (int k = 0; k < width; ++k) {
    const int offset = k - width / 2;
    const glm::dvec2 shift = steep ? glm::dvec2(offset, 0) : glm::dvec2(0, offset);
    const auto inside = clip(a + shift, b + shift, w, h);
    if (!inside) continue;
    OIIO::ImageBufAlgo::render_line(buffer, static_cast<int>(std::lround(inside->first.x)),
                                    static_cast<int>(std::lround(inside->first.y)),
                                    static_cast<int>(std::lround(inside->second.x)),
                                    static_cast<int>(std::lround(inside->second.y)), colour);
  }
}

// Only labels that fit the image whole are drawn.
bool text(OIIO::ImageBuf& buffer, glm::dvec2 at, const std::string& label,
          const std::array<float, 4>& colour, OIIO::ImageBufAlgo::TextAlignX align) {
  if (!reasonable(at)) return true;
  const OIIO::ROI size = OIIO::ImageBufAlgo::text_size(label, kFontSize_px, measure_font_path());
  if (!size.defined()) return false;  // the font did not load
  const double width = size.xend - size.xbegin;
  const double left = align == OIIO::ImageBufAlgo::TextAlignX::Right    ? at.x - width
                      : align == OIIO::ImageBufAlgo::TextAlignX::Center ? at.x - 0.5 * width
                                                                        : at.x;
  const double half = 0.5 * kFontSize_px + 2.0;  // vertically centred, halo included
  if (left < 1.0 || left + width > buffer.spec().width - 2.0 || at.y - half < 0.0 ||
      at.y + half > buffer.spec().height - 1.0) {
    return true;
  }
  return OIIO::ImageBufAlgo::render_text(
      buffer, static_cast<int>(std::lround(at.x)), static_cast<int>(std::lround(at.y)), label,
      kFontSize_px, measure_font_path(), colour, align, OIIO::ImageBufAlgo::TextAlignY::Center, 1);
}

std::array<float, 4> rgba(const glm::dvec3& c, float alpha = 1.0f) {
  return {static_cast<float>(c.r), static_cast<float>(c.g), static_cast<float>(c.b), alpha};
}

// Over a dark backing so it reads on any picture; opacity shown relative to the most opaque
// entry (the strip is about colour; a per-0.5 m opacity means nothing on screen).
bool draw_colour_scale(OIIO::ImageBuf& buffer, const io::RgbaImage& image, const ColourScale& scale,
                       const std::array<float, 4>& label_colour) {
  const auto [x0, y0, x1, y1] = colour_scale_strip_rect(image.width, image.height);
  if (x0 < 0 || y0 < 0 || x1 <= x0) return true;  // a frame too small for it
  OIIO::ImageBufAlgo::render_box(buffer, x0 - 1, y0 - 1, x1, y1, {0.12f, 0.12f, 0.12f, 1.0f}, true);
  double most_opaque = 0.0;
  for (const glm::dvec4& c : scale.strip) most_opaque = std::max(most_opaque, c.a);
  for (int x = x0; x < x1; ++x) {
    const double t = static_cast<double>(x - x0) / std::max(1, x1 - x0 - 1);
    const glm::dvec4& c = scale.strip[static_cast<std::size_t>(
        std::lround(t * static_cast<double>(scale.strip.size() - 1)))];
    const float alpha = most_opaque > 0.0 ? static_cast<float>(c.a / most_opaque) : 0.0f;
    OIIO::ImageBufAlgo::render_line(
        buffer, x, y0, x, y1 - 1,
        {static_cast<float>(c.r), static_cast<float>(c.g), static_cast<float>(c.b), alpha}, true);
  }
  if (scale.visible_from) {
    const double t = (*scale.visible_from - scale.lo) / (scale.hi - scale.lo);
    const int x = x0 + static_cast<int>(std::lround(t * (x1 - x0 - 1)));
    OIIO::ImageBufAlgo::render_line(buffer, x, y0 - 4, x, y1 + 3, label_colour, true);
  }
  const double label_y = y1 + 9.0;
  bool ok = text(buffer, {x0, label_y}, colour_scale_label(scale, scale.lo), label_colour,
                 OIIO::ImageBufAlgo::TextAlignX::Left);
  ok &= text(buffer, {x1, label_y}, colour_scale_label(scale, scale.hi), label_colour,
             OIIO::ImageBufAlgo::TextAlignX::Right);
  ok &= text(buffer, {x0 - 6.0, 0.5 * (y0 + y1)}, colour_scale_units(scale.db), label_colour,
             OIIO::ImageBufAlgo::TextAlignX::Right);
  return ok;
}

}  // namespace

const char* measure_font_path() { return "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf"; }

ColourScale colour_scale(const TransferFunction& transfer, const IntensityWindow& window,
                         const std::optional<io::DbScale>& db) {
  ColourScale scale;
  scale.lo = window.lo;
  scale.hi = window.hi;
  scale.db = db;
  for (int i = 0; i < kColourScaleSamples; ++i) {
    const double intensity = window.lo + (window.hi - window.lo) * i / (kColourScaleSamples - 1);
    scale.strip.push_back(transfer.evaluate(intensity));
  }
  // The table's resolution is fine enough for a tick a pixel wide.
  constexpr int kSteps = 1024;
  for (int i = 0; i <= kSteps; ++i) {
    const double intensity = window.lo + (window.hi - window.lo) * i / kSteps;
    if (transfer.evaluate(intensity).a > 0.0) {
      if (i > 0) scale.visible_from = intensity;
      break;
    }
  }
  return scale;
}

std::string colour_scale_label(const ColourScale& scale, double intensity) {
  if (scale.db) return fmt::format("{:.0f} dB", scale.db->db(intensity));
  return fmt::format("{:.2f}", intensity);
}

std::string colour_scale_units(const std::optional<io::DbScale>& db) {
  if (!db) return "intensity";
  return fmt::format("{} dB", io::to_string(db->quantity));
}

std::array<int, 4> colour_scale_strip_rect(std::uint32_t width, std::uint32_t height) {
  const int w = static_cast<int>(width), h = static_cast<int>(height);
  const int strip = std::clamp(w * 3 / 10, std::min(60, w / 2), 240);
  const int x1 = w - 10;
  const int y1 = h - 22;  // the labels below
  return {x1 - strip, y1 - 8, x1, y1};
}

std::vector<LegendMark> legend_marks(const std::vector<TrackPoint>& track, std::uint32_t bands,
                                     double band_duration_s) {
  std::vector<LegendMark> marks;
  for (std::uint32_t b = 1; b <= bands; ++b) {
    const double age = b * band_duration_s;
    for (std::size_t i = 0; i + 1 < track.size(); ++i) {
      const TrackPoint& older = track[i];
      const TrackPoint& newer = track[i + 1];
      // Oldest first: ages decrease along the track.
      if (older.age_s >= age && newer.age_s <= age && older.age_s > newer.age_s) {
        const double t = (older.age_s - age) / (older.age_s - newer.age_s);
        marks.push_back(
            {older.position + t * (newer.position - older.position), age, seconds_label(age)});
        break;
      }
    }
  }
  return marks;
}

std::vector<DepthTick> depth_ticks(const io::Aabb& bounds, double x, double y) {
  std::vector<DepthTick> ticks;
  if (bounds.empty()) return ticks;
  const double shallowest = std::max(-bounds.max.z, 0.0);
  const double deepest = -bounds.min.z;
  for (double depth = std::ceil(shallowest / kDepthTick_m) * kDepthTick_m; depth <= deepest;
       depth += kDepthTick_m) {
    ticks.push_back({{x, y, -depth}, depth, fmt::format("{:g} m", depth)});
  }
  return ticks;
}

std::vector<Segment> grid_lines(const io::Aabb& bounds, double depth_m) {
  std::vector<Segment> lines;
  if (bounds.empty()) return lines;
  const double z = -depth_m;
  for (double x = std::ceil(bounds.min.x / kGridSpacing_m) * kGridSpacing_m; x <= bounds.max.x;
       x += kGridSpacing_m) {
    lines.push_back({{x, bounds.min.y, z}, {x, bounds.max.y, z}});
  }
  for (double y = std::ceil(bounds.min.y / kGridSpacing_m) * kGridSpacing_m; y <= bounds.max.y;
       y += kGridSpacing_m) {
    lines.push_back({{bounds.min.x, y, z}, {bounds.max.x, y, z}});
  }
  return lines;
}

SchoolLabel school_label(const reconstruction::School& school) {
  return {{school.centroid_m.x, school.centroid_m.y, school.bounds_max_m.z},
          fmt::format("#{}  {:.0f} m  {:.0f} m³", school.id, school.depth_m(), school.volume_m3)};
}

bool draw_measures(io::RgbaImage& image, const MeasureFrame& frame) {
  OIIO::ImageBuf buffer(OIIO::ImageSpec(static_cast<int>(image.width),
                                        static_cast<int>(image.height), 4, OIIO::TypeDesc::UINT8),
                        image.pixels.data());
  bool font_ok = true;
  auto pixel = [&](const glm::dvec3& p) { return to_pixel(frame.world_to_clip, p, image); };
  const std::array<float, 4> label_colour{0.92f, 0.92f, 0.92f, 1.0f};

  if (frame.grid_depth_m) {
    for (const Segment& s : grid_lines(frame.bounds, *frame.grid_depth_m)) {
      const auto a = pixel(s.from), b = pixel(s.to);
      if (a && b) line(buffer, *a, *b, {0.6f, 0.6f, 0.6f, 0.55f}, 1);
    }
  }
  if (frame.depth_axis && !frame.bounds.empty()) {
    // The vertical edge drawn leftmost in the image.
    std::optional<glm::dvec2> best;
    glm::dvec2 edge{frame.bounds.min.x, frame.bounds.min.y};
    for (int corner = 0; corner < 4; ++corner) {
      const glm::dvec2 xy((corner & 1) ? frame.bounds.max.x : frame.bounds.min.x,
                          (corner & 2) ? frame.bounds.max.y : frame.bounds.min.y);
      const auto top = pixel({xy.x, xy.y, frame.bounds.max.z});
      if (top && (!best || top->x < best->x)) {
        best = top;
        edge = xy;
      }
    }
    const auto top = pixel({edge.x, edge.y, frame.bounds.max.z});
    const auto bottom = pixel({edge.x, edge.y, frame.bounds.min.z});
    if (top && bottom) line(buffer, *top, *bottom, label_colour, 1);
    // A tick every 10 m; labels only as often as keeps them apart (15 pixels).
    std::optional<glm::dvec2> last_label;
    for (const DepthTick& tick : depth_ticks(frame.bounds, edge.x, edge.y)) {
      if (const auto at = pixel(tick.position)) {
        line(buffer, *at, *at - glm::dvec2(6.0, 0.0), label_colour, 1);
        if (!last_label || glm::length(*at - *last_label) >= kLabelSpacing_px) {
          font_ok &= text(buffer, *at - glm::dvec2(9.0, 0.0), tick.label, label_colour,
                          OIIO::ImageBufAlgo::TextAlignX::Right);
          last_label = at;
        }
      }
    }
  }
  if (frame.legend && frame.track.size() >= 2) {
    const double window = frame.bands * frame.band_duration_s;
    for (std::size_t i = 0; i + 1 < frame.track.size(); ++i) {
      const TrackPoint& a = frame.track[i];
      const TrackPoint& b = frame.track[i + 1];
      const double age = 0.5 * (a.age_s + b.age_s);
      if (age > window) continue;  // older than the outlines show
      const auto band = std::min(static_cast<std::size_t>(age / frame.band_duration_s),
                                 static_cast<std::size_t>(frame.bands - 1));
      const glm::dvec3 colour =
          band < frame.band_colours.size() ? frame.band_colours[band] : glm::dvec3(1.0);
      const auto pa = pixel(a.position), pb = pixel(b.position);
      if (pa && pb) line(buffer, *pa, *pb, rgba(colour), 3);
    }
    std::optional<glm::dvec2> last_label;
    for (const LegendMark& mark : legend_marks(frame.track, frame.bands, frame.band_duration_s)) {
      if (const auto at = pixel(mark.position)) {
        line(buffer, *at - glm::dvec2(0.0, 4.0), *at - glm::dvec2(0.0, 10.0), label_colour, 1);
        if (!last_label || glm::length(*at - *last_label) >= 2.0 * kLabelSpacing_px) {
          font_ok &= text(buffer, *at - glm::dvec2(0.0, 18.0), mark.label, label_colour,
                          OIIO::ImageBufAlgo::TextAlignX::Center);
          last_label = at;
        }
      }
    }
  }
  for (const SchoolLabel& label : frame.school_labels) {
    if (const auto at = pixel(label.position)) {
      line(buffer, *at, *at - glm::dvec2(0.0, 8.0), label_colour, 1);
      font_ok &= text(buffer, *at - glm::dvec2(0.0, 15.0), label.text, label_colour,
                      OIIO::ImageBufAlgo::TextAlignX::Center);
    }
  }
  if (frame.colour_scale && !frame.colour_scale->strip.empty()) {
    font_ok &= draw_colour_scale(buffer, image, *frame.colour_scale, label_colour);
  }
  return font_ok;
}

}  // namespace echoslice::render
