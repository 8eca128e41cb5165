#include "cpu_reference.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>

#include <glm/geometric.hpp>

#include "echoslice/reconstruction/hexahedron.hpp"
#include "echoslice/reconstruction/plane_slicing.hpp"
#include "echoslice/reconstruction/scan_pairing.hpp"
#include "echoslice/render/core/occlusion_kernel.hpp"

namespace echoslice::testing {

namespace {

using reconstruction::SliceVertex;

struct Attributes {
  glm::dvec2 older_plane, newer_plane;
  double w;
};

struct Triangle {
  SliceVertex v[3];
};

// Bilinear interpolation of a scan's intensities at continuous pixel (u, v), centres at +½,
// clamped to the edge texels of the scan (the renderer's texture clamps the same way, and
// sampling stays inside the valid rectangle anyway).
double bilinear(const io::Scan& scan, double u, double v) {
  const double x = u - 0.5, y = v - 0.5;
  const double fx = std::floor(x), fy = std::floor(y);
  const double tx = x - fx, ty = y - fy;
  auto texel = [&](double cx, double cy) {
    const auto ix = static_cast<std::uint32_t>(std::clamp(cx, 0.0, scan.width - 1.0));
    const auto iy = static_cast<std::uint32_t>(std::clamp(cy, 0.0, scan.height - 1.0));
    return static_cast<double>(scan.intensity(ix, iy));
  };
  return (1 - ty) * ((1 - tx) * texel(fx, fy) + tx * texel(fx + 1, fy)) +
         ty * ((1 - tx) * texel(fx, fy + 1) + tx * texel(fx + 1, fy + 1));
}

// docs/rendering.md "Sampling": plane point → pixel coordinates, or none outside the valid
// rectangle.
bool pixel_of(const io::Scan& scan, glm::dvec2 p, glm::dvec2& pixel, glm::dvec2& unclamped) {
  if (const auto* g = std::get_if<io::CartesianGeometry>(&scan.geometry)) {
    pixel = {(p.x - g->origin_m[0]) / g->spacing_m[0], (p.y - g->origin_m[1]) / g->spacing_m[1]};
  } else {
    const auto& f = std::get<io::FanGeometry>(scan.geometry);
    const auto edges = io::fan_edge_angles_deg(f);
    const double phi = std::atan2(p.x, p.y) * 180.0 / std::numbers::pi;
    pixel = {(phi - edges[0]) / (edges[1] - edges[0]) * scan.width,
             (glm::length(p) - f.range_start_m) / (f.range_stop_m - f.range_start_m) * scan.height};
  }
  unclamped = pixel;
  const io::PixelRect r = scan.valid_rect();
  const double x0 = r.x, y0 = r.y, x1 = r.x + r.width, y1 = r.y + r.height;
  if (pixel.x < x0 || pixel.y < y0 || pixel.x > x1 || pixel.y > y1) return false;
  pixel = {std::clamp(pixel.x, x0 + 0.5, x1 - 0.5), std::clamp(pixel.y, y0 + 0.5, y1 - 0.5)};
  return true;
}

glm::dvec4 classify(const std::vector<float>& table, double intensity) {
  const double x = std::clamp(intensity, 0.0, 1.0) * (render::kTransferTableSize - 1);
  const int i0 = std::min(static_cast<int>(std::floor(x)), render::kTransferTableSize - 2);
  const double t = x - i0;
  glm::dvec4 out;
  for (int c = 0; c < 4; ++c) {
    out[c] = (1 - t) * table[static_cast<std::size_t>(4 * i0 + c)] +
             t * table[static_cast<std::size_t>(4 * (i0 + 1) + c)];
  }
  return out;
}

// A tile owns the pixels [x, x + width) × [y, y + height), and the valid extent's far edges.
bool owns(const reconstruction::Hexahedron& h, const io::Scan& older, glm::dvec2 pixel) {
  const io::PixelRect& t = h.older_tile;
  const io::PixelRect v = older.valid_rect();
  const bool last_u = t.x + t.width >= v.x + v.width;
  const bool last_v = t.y + t.height >= v.y + v.height;
  return pixel.x >= t.x && pixel.y >= t.y && (last_u || pixel.x < t.x + t.width) &&
         (last_v || pixel.y < t.y + t.height);
}

}  // namespace

ReferenceFrame render_reference(const std::vector<io::Scan>& scans, std::uint32_t capacity,
                                const render::RenderSettings& settings, std::uint32_t tile_grid) {
  reconstruction::ScanStore store(capacity, std::nullopt, tile_grid);
  std::map<std::uint32_t, const io::Scan*> by_layer;
  for (const io::Scan& scan : scans) by_layer[store.insert(scan).layer] = &scan;
  const std::uint32_t n = store.capacity();
  auto layer_scan = [&](std::uint32_t r) -> const io::Scan& { return *by_layer.at(r % n); };

  const auto pairs = settings.skip_tolerance_m ? reconstruction::pair_scans_within(
                                                     store, *settings.skip_tolerance_m,
                                                     settings.skip == 1 ? 32 : settings.skip)
                                               : reconstruction::pair_scans(store, settings.skip);
  const auto hexahedra = reconstruction::build_hexahedra(store, pairs).hexahedra;
  io::Aabb bounds;
  for (std::uint32_t layer : store.live_layers())
    bounds.extend(io::world_bounds(layer_scan(layer)));

  const double W = settings.width, H = settings.height, aspect = W / H;
  const render::Camera camera = settings.camera.value_or(render::default_camera(bounds, aspect));
  const glm::dvec3 forward = glm::normalize(camera.target - camera.eye);
  const glm::dvec3 right = glm::normalize(glm::cross(forward, camera.up));
  const glm::dvec3 up = glm::cross(right, forward);
  const bool perspective = !camera.ortho_height_m;

  double d_near = 1e300, d_far = -1e300;
  for (int c = 0; c < 8; ++c) {
    const glm::dvec3 p((c & 1) ? bounds.max.x : bounds.min.x, (c & 2) ? bounds.max.y : bounds.min.y,
                       (c & 4) ? bounds.max.z : bounds.min.z);
    d_near = std::min(d_near, glm::dot(p - camera.eye, forward));
    d_far = std::max(d_far, glm::dot(p - camera.eye, forward));
  }
  const double d0 = perspective ? std::max(1e-3 * std::max(d_far, 1e-3), d_near) : d_near;
  double spacing = settings.sample_spacing_m.value_or(0.0);
  if (!settings.sample_spacing_m) {
    if (settings.planes) {
      spacing = (d_far - d0) / *settings.planes;
    } else {
      const auto& newest = store.newest();
      if (const auto* g = std::get_if<io::CartesianGeometry>(&newest.geometry)) {
        spacing = std::min(g->spacing_m[0], g->spacing_m[1]);
      } else {
        const auto& f = std::get<io::FanGeometry>(newest.geometry);
        spacing = (f.range_stop_m - f.range_start_m) / newest.height;
      }
    }
  }
  const auto planes = static_cast<int>(std::ceil((d_far - d0) / spacing));

  // Polygons of each plane, newest hexahedron first, as triangle strips.
  const std::vector<float> table = settings.transfer.tabulate(render::kTransferTableSize);
  std::vector<std::vector<std::pair<const reconstruction::Hexahedron*, std::vector<Triangle>>>>
      polygons(static_cast<std::size_t>(planes));
  for (int i = 0; i < planes; ++i) {
    const double depth = d0 + (i + 0.5) * spacing;
    const reconstruction::SlicePlane plane{forward, depth + glm::dot(forward, camera.eye)};
    for (auto it = hexahedra.rbegin(); it != hexahedra.rend(); ++it) {
      const auto& h = *it;
      if (settings.compositing == render::Compositing::AlphaBlend &&
          settings.transfer.transparent_over(h.min_intensity, h.max_intensity)) {
        continue;
      }
      const auto polygon = reconstruction::slice_hexahedron(h, plane, right);
      if (polygon.size() < 3) continue;
      std::vector<int> strip;
      int front = 0, back = static_cast<int>(polygon.size()) - 1;
      strip.push_back(0);
      for (std::size_t s = 1; s < polygon.size(); ++s) strip.push_back((s & 1) ? ++front : back--);
      std::vector<Triangle> triangles;
      for (std::size_t t = 0; t + 2 < strip.size(); ++t) {
        triangles.push_back({{polygon[static_cast<std::size_t>(strip[t])],
                              polygon[static_cast<std::size_t>(strip[t + 1])],
                              polygon[static_cast<std::size_t>(strip[t + 2])]}});
      }
      polygons[static_cast<std::size_t>(i)].push_back({&h, std::move(triangles)});
    }
  }

  ReferenceFrame frame;
  frame.image.width = settings.width;
  frame.image.height = settings.height;
  frame.image.pixels.resize(std::size_t{settings.width} * settings.height * 4);
  frame.alpha.resize(std::size_t{settings.width} * settings.height);
  const double tan_half = std::tan(camera.vertical_fov_deg * std::numbers::pi / 360.0);
  const std::size_t pixel_count = std::size_t{settings.width} * settings.height;
  std::vector<glm::dvec3> ray_origin(pixel_count), ray_direction(pixel_count);
  for (std::uint32_t j = 0; j < settings.height; ++j) {
    for (std::uint32_t i = 0; i < settings.width; ++i) {
      const double x_ndc = 2.0 * (i + 0.5) / W - 1.0;
      const double y_ndc = 1.0 - 2.0 * (j + 0.5) / H;
      glm::dvec3 origin = camera.eye, direction = forward;
      if (perspective) {
        direction =
            glm::normalize(x_ndc * tan_half * aspect * right + y_ndc * tan_half * up + forward);
      } else {
        const double h = *camera.ortho_height_m / 2.0;
        origin += x_ndc * h * aspect * right + y_ndc * h * up;
      }
      ray_origin[std::size_t{j} * settings.width + i] = origin;
      ray_direction[std::size_t{j} * settings.width + i] = direction;
    }
  }

  // Plane k at pixel: each sample's straight colour and corrected opacity, newest polygon
  // first (docs/rendering.md, "Sampling", "Optical model").
  auto plane_samples = [&](std::size_t pixel, int k, auto&& on_sample) {
    const double depth = d0 + (k + 0.5) * spacing;
    const glm::dvec3 origin = ray_origin[pixel], direction = ray_direction[pixel];
    const double t =
        (depth - glm::dot(origin - camera.eye, forward)) / glm::dot(direction, forward);
    const glm::dvec3 p = origin + t * direction;
    const double path = perspective ? spacing * glm::length(p - camera.eye) / depth : spacing;
    for (const auto& [h, triangles] : polygons[static_cast<std::size_t>(k)]) {
      bool covered = false;
      Attributes at{};
      for (const Triangle& tri : triangles) {
        const glm::dvec3 e1 = tri.v[1].world - tri.v[0].world;
        const glm::dvec3 e2 = tri.v[2].world - tri.v[0].world;
        const glm::dvec3 q = p - tri.v[0].world;
        const double d11 = glm::dot(e1, e1), d12 = glm::dot(e1, e2), d22 = glm::dot(e2, e2);
        const double q1 = glm::dot(q, e1), q2 = glm::dot(q, e2);
        const double det = d11 * d22 - d12 * d12;
        if (std::abs(det) < 1e-30) continue;
        const double b1 = (d22 * q1 - d12 * q2) / det;
        const double b2 = (d11 * q2 - d12 * q1) / det;
        const double b0 = 1.0 - b1 - b2;
        if (b0 < 0 || b1 < 0 || b2 < 0) continue;
        at.older_plane =
            b0 * tri.v[0].older_plane + b1 * tri.v[1].older_plane + b2 * tri.v[2].older_plane;
        at.newer_plane =
            b0 * tri.v[0].newer_plane + b1 * tri.v[1].newer_plane + b2 * tri.v[2].newer_plane;
        at.w = b0 * tri.v[0].w + b1 * tri.v[1].w + b2 * tri.v[2].w;
        covered = true;
        break;
      }
      if (!covered) continue;
      const io::Scan& older = layer_scan(h->pair.older_r);
      const io::Scan& newer = layer_scan(h->pair.newer_r);
      const bool same = older.width == newer.width && older.height == newer.height &&
                        older.geometry == newer.geometry &&
                        older.valid_rect() == newer.valid_rect();
      double intensity;
      glm::dvec2 pa, pb, ua, ub;
      if (same) {
        if (!pixel_of(older, at.older_plane + at.w * (at.newer_plane - at.older_plane), pa, ua) ||
            !owns(*h, older, ua)) {
          continue;
        }
        const double r = h->pair.older_r + at.w * (h->pair.newer_r - h->pair.older_r);
        const auto r0 = static_cast<std::uint32_t>(std::min(std::floor(r), static_cast<double>(n)));
        const double tr = r - r0;
        const double i0 = bilinear(layer_scan(r0), pa.x, pa.y);
        const double i1 = tr > 0.0 ? bilinear(layer_scan(std::min(r0 + 1, n)), pa.x, pa.y) : i0;
        intensity = (1 - tr) * i0 + tr * i1;
      } else {
        if (!pixel_of(older, at.older_plane, pa, ua) || !owns(*h, older, ua) ||
            !pixel_of(newer, at.newer_plane, pb, ub)) {
          continue;
        }
        intensity = (1 - at.w) * bilinear(older, pa.x, pa.y) + at.w * bilinear(newer, pb.x, pb.y);
      }
      const glm::dvec4 c = classify(table, intensity);
      const double a =
          1.0 - std::pow(std::max(1.0 - c.a, 0.0), path / settings.transfer.reference_spacing_m());
      on_sample(glm::dvec3(c), a);
      // Overwrite: the newest polygon with data here replaces older ones, even if clear.
      if (settings.compositing == render::Compositing::Overwrite) break;
    }
  };

  std::vector<glm::dvec3> colour(pixel_count, glm::dvec3(0.0));
  std::vector<double> alpha(pixel_count, 0.0);
  const bool shaded = settings.light.enabled && planes > 0;
  if (!shaded) {
    for (std::size_t pixel = 0; pixel < pixel_count; ++pixel) {
      for (int k = 0; k < planes; ++k) {
        plane_samples(pixel, k, [&](glm::dvec3 c, double a) {
          if (a <= 0.0) return;
          colour[pixel] += (1.0 - alpha[pixel]) * a * c;
          alpha[pixel] += (1.0 - alpha[pixel]) * a;
        });
      }
    }
  } else {
    // docs/rendering.md, "Shading": steps of planes; B = G_ε * O before each, on a grid of
    // light rays; samples shaded by S = B / (1 + B) through the shadow transfer function;
    // O = B + the step's opacity. Frame buffers in GL's orientation (row 0 at the bottom),
    // texel and pixel centres at +½.
    const render::Light& light = settings.light;
    const bool back = render::light_behind(light);
    const std::uint32_t f = settings.shadows.buffer_divisor;
    const double focal = perspective ? H / (2.0 * tan_half) : H / *camera.ortho_height_m;
    auto ppm = [&](double z) { return perspective ? focal / z : focal; };
    const auto plane_count = static_cast<std::uint32_t>(planes);
    auto plane_of = [&](std::uint32_t drawn) { return back ? plane_count - 1 - drawn : drawn; };
    auto depth_of_drawn = [&](double drawn) {
      return d0 + ((back ? plane_count - 1 - drawn : drawn) + 0.5) * spacing;
    };
    const double sign = back ? -1.0 : 1.0;
    const double reference_s = sign * depth_of_drawn(0);
    const render::OcclusionKernel plane_kernel = render::build_occlusion_kernel(light, spacing, 21);
    const render::KernelMoments moments = render::kernel_moments(plane_kernel);
    const glm::dvec2 drift = moments.mean / spacing;
    double texel = f / ppm(d0 + 0.5 * (d_far - d0));
    glm::dvec2 lo(1e300), hi(-1e300);
    for (int c = 0; c < 8; ++c) {
      const glm::dvec3 p((c & 1) ? bounds.max.x : bounds.min.x,
                         (c & 2) ? bounds.max.y : bounds.min.y,
                         (c & 4) ? bounds.max.z : bounds.min.z);
      const glm::dvec3 r = p - camera.eye;
      const double depth = glm::dot(r, forward);
      const double z = std::max(depth, d0);
      const glm::dvec2 lateral =
          glm::dvec2(glm::dot(r, right), glm::dot(r, up)) * (perspective ? z / depth : 1.0);
      const glm::dvec2 ray = lateral + (sign * z - reference_s) * drift;
      lo = glm::min(lo, ray);
      hi = glm::max(hi, ray);
    }
    texel = std::max({texel, (hi.x - lo.x) / 2044.0, (hi.y - lo.y) / 2044.0});
    const glm::dvec2 origin = lo - 2.0 * texel;
    const auto gw = static_cast<std::uint32_t>(std::ceil((hi.x - lo.x) / texel) + 4.0);
    const auto gh = static_cast<std::uint32_t>(std::ceil((hi.y - lo.y) / texel) + 4.0);
    const glm::dmat2 plane_covariance = moments.covariance / (texel * texel);
    std::uint32_t per_step = settings.shadows.planes_per_step.value_or(0);
    if (per_step == 0) {
      const double trace = plane_covariance[0][0] + plane_covariance[1][1];
      per_step = static_cast<std::uint32_t>(
          std::clamp(std::floor(std::min(0.9 / trace, 2.0 * texel / spacing)), 1.0, 16.0));
    }
    std::vector<render::KernelTap> taps;  // offsets in texels
    if (const auto stencil = render::covariance_stencil(plane_covariance * double(per_step))) {
      for (int k = 0; k < 9; ++k) {
        taps.push_back({glm::dvec2(k % 3 - 1, k / 3 - 1), (*stencil)[static_cast<std::size_t>(k)]});
      }
    } else {
      const render::OcclusionKernel wide =
          render::build_occlusion_kernel(light, spacing * std::sqrt(double(per_step)), 5);
      const glm::dvec2 mean = render::kernel_moments(wide).mean;
      for (const render::KernelTap& tap : wide.taps) {
        taps.push_back({(tap.offset - mean) / texel, tap.weight});
      }
    }
    const std::vector<float> shadow_table =
        settings.shadows.transfer.tabulate(render::kShadowTableSize);
    auto shadow_of = [&](double s) {
      const double x = std::clamp(s, 0.0, 1.0) * (render::kShadowTableSize - 1);
      const int i0 = std::min(static_cast<int>(std::floor(x)), render::kShadowTableSize - 2);
      const double t = x - i0;
      glm::dvec4 out;
      for (int c = 0; c < 4; ++c) {
        out[c] = (1 - t) * shadow_table[static_cast<std::size_t>(4 * i0 + c)] +
                 t * shadow_table[static_cast<std::size_t>(4 * (i0 + 1) + c)];
      }
      return out;
    };
    // Bilinear with zero beyond the edges (GL's linear filter, clamp to a zero border).
    auto sample = [](const std::vector<double>& buffer, std::uint32_t w, std::uint32_t h,
                     glm::dvec2 at_texel) {
      const double fx = std::floor(at_texel.x - 0.5), fy = std::floor(at_texel.y - 0.5);
      const double tx = at_texel.x - 0.5 - fx, ty = at_texel.y - 0.5 - fy;
      auto at = [&](double cx, double cy) {
        if (cx < 0 || cy < 0 || cx >= w || cy >= h) return 0.0;
        return buffer[static_cast<std::size_t>(cy) * w + static_cast<std::size_t>(cx)];
      };
      return (1 - ty) * ((1 - tx) * at(fx, fy) + tx * at(fx + 1, fy)) +
             ty * ((1 - tx) * at(fx, fy + 1) + tx * at(fx + 1, fy + 1));
    };
    const glm::dvec2 centre(0.5 * W, 0.5 * H);
    const std::uint32_t steps = (plane_count + per_step - 1) / per_step;
    std::vector<double> occlusion(std::size_t{gw} * gh, 0.0), blurred(occlusion.size(), 0.0);
    std::vector<double> step_alpha(pixel_count);
    for (std::uint32_t step = 0; step < steps; ++step) {
      const std::uint32_t t0 = step * per_step, t1 = std::min(t0 + per_step, plane_count);
      for (std::uint32_t y = 0; y < gh; ++y) {
        for (std::uint32_t x = 0; x < gw; ++x) {
          double sum = 0.0;
          for (const render::KernelTap& tap : taps) {
            sum +=
                tap.weight * sample(occlusion, gw, gh, glm::dvec2(x + 0.5, y + 0.5) + tap.offset);
          }
          blurred[std::size_t{y} * gw + x] = sum;
        }
      }
      std::fill(step_alpha.begin(), step_alpha.end(), 0.0);
      for (std::uint32_t drawn = t0; drawn < t1; ++drawn) {
        const int k = static_cast<int>(plane_of(drawn));
        const double z = depth_of_drawn(drawn);
        for (std::uint32_t j = 0; j < settings.height; ++j) {
          for (std::uint32_t i = 0; i < settings.width; ++i) {
            const std::size_t pixel = std::size_t{j} * settings.width + i;
            const std::uint32_t gl_y = settings.height - 1 - j;
            const glm::dvec2 lateral = (glm::dvec2(i + 0.5, gl_y + 0.5) - centre) / ppm(z);
            const glm::dvec2 q = (lateral + (sign * z - reference_s) * drift - origin) / texel;
            const double b = sample(blurred, gw, gh, q);
            const glm::dvec4 shadow = shadow_of(b / (1.0 + b));
            glm::dvec3 plane_colour(0.0);
            double plane_alpha = 0.0;
            plane_samples(pixel, k, [&](glm::dvec3 c, double a) {
              if (a <= 0.0) return;
              const glm::dvec3 shaded_colour = (1.0 - shadow.a) * c + shadow.a * glm::dvec3(shadow);
              plane_colour += (1.0 - plane_alpha) * a * shaded_colour;
              plane_alpha += (1.0 - plane_alpha) * a;
              step_alpha[std::size_t{gl_y} * settings.width + i] += a;
            });
            if (back) {  // over: the plane in front of what lies behind it
              colour[pixel] = plane_colour + (1.0 - plane_alpha) * colour[pixel];
              alpha[pixel] = plane_alpha + (1.0 - plane_alpha) * alpha[pixel];
            } else {
              colour[pixel] += (1.0 - alpha[pixel]) * plane_colour;
              alpha[pixel] += (1.0 - alpha[pixel]) * plane_alpha;
            }
          }
        }
      }
      const double middle = depth_of_drawn(0.5 * (t0 + t1 - 1));
      const glm::dvec2 step_drift = (sign * middle - reference_s) * drift;
      const double r = 0.25 * texel * ppm(middle);
      for (std::uint32_t y = 0; y < gh; ++y) {
        for (std::uint32_t x = 0; x < gw; ++x) {
          const glm::dvec2 lateral = origin + glm::dvec2(x + 0.5, y + 0.5) * texel - step_drift;
          const glm::dvec2 p = centre + lateral * ppm(middle);
          double mean = 0.0;
          for (glm::dvec2 o :
               {glm::dvec2(-r, -r), glm::dvec2(r, -r), glm::dvec2(-r, r), glm::dvec2(r, r)}) {
            mean += 0.25 * sample(step_alpha, settings.width, settings.height, p + o);
          }
          occlusion[std::size_t{y} * gw + x] = blurred[std::size_t{y} * gw + x] + mean;
        }
      }
    }
  }

  for (std::uint32_t j = 0; j < settings.height; ++j) {
    for (std::uint32_t i = 0; i < settings.width; ++i) {
      const std::size_t pixel = std::size_t{j} * settings.width + i;
      const glm::dvec3 out = colour[pixel] + (1.0 - alpha[pixel]) * settings.background;
      std::uint8_t* px = frame.image.at(i, j);
      for (int c = 0; c < 3; ++c) {
        px[c] = static_cast<std::uint8_t>(std::lround(255.0 * std::clamp(out[c], 0.0, 1.0)));
      }
      px[3] = 255;
      frame.alpha[pixel] = alpha[pixel];
    }
  }
  return frame;
}

}  // namespace echoslice::testing
