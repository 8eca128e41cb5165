#include "echoslice/render/volume_renderer.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <deque>
#include <stdexcept>
#include <variant>

#include <fmt/format.h>
#include <glm/gtc/matrix_transform.hpp>

#include "echoslice/io/core/assert.hpp"
#include "echoslice/reconstruction/hexahedron.hpp"
#include "echoslice/reconstruction/scan_pairing.hpp"
#include "echoslice/reconstruction/store_admission.hpp"
#include "echoslice/render/core/frame_plan.hpp"
#include "echoslice/render/core/framing.hpp"
#include "echoslice/render/core/measures.hpp"
#include "gl/async_readback.hpp"
#include "volume/composite_pass.hpp"
#include "volume/outline_pass.hpp"
#include "volume/scan_store_gl.hpp"
#include "volume/shading_pass.hpp"
#include "volume/slice_frame.hpp"
#include "volume/slice_pass.hpp"
#include "volume/visible_set.hpp"

namespace echoslice::render {

namespace {

using namespace detail;

// The finest in-plane sample spacing of a scan: the default distance between planes.
double resolution_m(const reconstruction::StoredScan& scan) {
  if (const auto* g = std::get_if<io::CartesianGeometry>(&scan.geometry)) {
    return std::min(g->spacing_m[0], g->spacing_m[1]);
  }
  const auto& f = std::get<io::FanGeometry>(scan.geometry);
  return (f.range_stop_m - f.range_start_m) / scan.height;
}

}  // namespace

// The frame's passes in order: the visible set, the slices (shading's steps and the outlines'
// passes between and after them), the composite and its readback.
struct VolumeRenderer::Impl {
  reconstruction::ScanStore store;
  ScanStoreGL store_gl;

  VisibleSet visible;  // the hexahedra drawn, and the transfer table
  FramePlan plan;      // the last frame's, its vectors reused
  SlicePass slices;
  ShadingPass shading;   // occlusion shading's targets and passes
  OutlinePass outlines;  // temporal outlines' targets and passes
  CompositePass composite;
  GLVertexArray empty_vao = create_vertex_array();

  FrameStats stats;

  // default_camera()'s last answer and what it was worked out for.
  std::optional<Camera> framed;
  std::uint64_t framed_generation = ~0ull;
  std::vector<TransferPoint> framed_points;
  double framed_aspect = 0.0;

  glm::dmat4 world_to_clip{1.0};  // of the frame being rendered, absolute world coordinates
  std::optional<MeasureFrame> frame_measures(const RenderSettings& settings);
  void draw_frame_measures(io::RgbaImage& image, const MeasureFrame& frame);

  // render_async(): finish() starts a readback instead of reading; each frame in flight keeps
  // its measures, taken when it was rendered.
  bool read_async = false;
  std::deque<std::optional<MeasureFrame>> pending_measures;

  Impl(std::uint32_t capacity, std::optional<double> ttl, std::uint32_t tile_grid,
       reconstruction::NearField near_field, reconstruction::Seabed seabed)
      : store(capacity, ttl, tile_grid, near_field, seabed) {}

  // `inner` is the volume's rendering (render_scaled), `settings` the output's size.
  void ensure_targets(const RenderSettings& settings, const RenderSettings& inner) {
    slices.ensure(inner.width, inner.height);
    composite.ensure(settings.width, settings.height);
  }

  // The accumulated frame over the background into RGBA8 (scaled up from the volume's size
  // where that is smaller), read back (row 0 at the top), with the measures drawn over it.
  io::RgbaImage finish(const RenderSettings& settings, bool measures = true) {
    const bool outlined = settings.outlines.enabled && outlines.ready();
    glViewport(0, 0, static_cast<GLsizei>(settings.width), static_cast<GLsizei>(settings.height));
    composite.draw(settings, slices.accumulation(), outlined ? &outlines : nullptr, empty_vao.get(),
                   slices.width() != settings.width || slices.height() != settings.height);
    if (read_async) {
      // The measures are drawn on the CPU after the readback, from the store as it is now.
      pending_measures.push_back(measures ? frame_measures(settings) : std::nullopt);
      composite.start_readback(settings.width, settings.height);
      return {};
    }
    io::RgbaImage image = composite.read(settings.width, settings.height);
    if (measures) {
      if (const auto frame = frame_measures(settings)) draw_frame_measures(image, *frame);
    }
    return image;
  }
};

namespace {

void check_capacity(std::uint32_t capacity) {
  if (capacity > VolumeRenderer::largest_capacity()) {
    throw std::runtime_error(
        fmt::format("a store of {} scans needs {} texture layers, and this OpenGL allows {} "
                    "(GL_MAX_3D_TEXTURE_SIZE); use at most {} (store.capacity, --capacity)",
                    capacity, capacity + 1, VolumeRenderer::largest_capacity() + 1,
                    VolumeRenderer::largest_capacity()));
  }
}

}  // namespace

std::uint32_t VolumeRenderer::largest_scan_side() {
  GLint size = 0;
  glGetIntegerv(GL_MAX_3D_TEXTURE_SIZE, &size);
  return static_cast<std::uint32_t>(std::max(size, 2));
}

std::uint32_t VolumeRenderer::largest_capacity() { return largest_scan_side() - 1; }

VolumeRenderer::VolumeRenderer(std::uint32_t capacity, std::optional<double> time_to_live_s,
                               std::uint32_t tile_grid, reconstruction::NearField near_field,
                               reconstruction::Seabed seabed)
    : impl_((check_capacity(capacity),
             std::make_unique<Impl>(capacity, time_to_live_s, tile_grid, near_field, seabed))) {}

VolumeRenderer::~VolumeRenderer() = default;

namespace {

io::Status storable(const reconstruction::ScanStore& store, const io::Scan& scan,
                    std::uint32_t side) {
  std::optional<reconstruction::NewestScan> newest;
  if (!store.empty()) newest = {store.newest().sequence, store.newest().timestamp_s};
  return reconstruction::admissible(scan, side, newest);
}

}  // namespace

io::Status VolumeRenderer::insert(const io::Scan& scan, const OnStored& on_stored) {
  if (io::Status ok = storable(impl_->store, scan, largest_scan_side()); !ok) return ok;
  const reconstruction::LayerUpload upload = impl_->store.insert(scan);
  if (on_stored) on_stored(scan, impl_->store.layer(upload.layer));
  impl_->store_gl.upload(scan, upload, impl_->store);
  return io::Success{};
}

std::vector<io::Status> VolumeRenderer::insert_batch(const std::vector<io::Scan>& scans,
                                                     const OnStored& on_stored) {
  const std::uint32_t side = largest_scan_side();
  std::vector<io::Status> statuses;
  statuses.reserve(scans.size());
  // Per layer, the batch's last scan stored there (and whether it also fills the parity
  // layer), in the order of those last arrivals.
  std::vector<std::pair<std::size_t, reconstruction::LayerUpload>> finals;
  std::vector<std::size_t> final_of_layer;
  for (std::size_t i = 0; i < scans.size(); ++i) {
    statuses.push_back(storable(impl_->store, scans[i], side));
    if (!statuses.back()) continue;
    const reconstruction::LayerUpload upload = impl_->store.insert(scans[i]);
    if (on_stored) on_stored(scans[i], impl_->store.layer(upload.layer));
    if (final_of_layer.size() <= upload.layer) final_of_layer.resize(upload.layer + 1, SIZE_MAX);
    if (final_of_layer[upload.layer] != SIZE_MAX) {
      finals[final_of_layer[upload.layer]].first = SIZE_MAX;  // superseded
    }
    final_of_layer[upload.layer] = finals.size();
    finals.push_back({i, upload});
  }
  for (const auto& [index, upload] : finals) {
    if (index != SIZE_MAX) impl_->store_gl.upload(scans[index], upload, impl_->store);
  }
  return statuses;
}

void VolumeRenderer::set_capacity(std::uint32_t capacity) {
  check_capacity(capacity);
  const auto moves = impl_->store.set_capacity(capacity);
  impl_->store_gl.relayout(moves, impl_->store);
}

const reconstruction::ScanStore& VolumeRenderer::store() const { return impl_->store; }
const FrameStats& VolumeRenderer::last_frame() const { return impl_->stats; }

io::Aabb VolumeRenderer::live_bounds() {
  VisibleSet& visible = impl_->visible;
  visible.rebuild(impl_->store, visible.built_skip == 0 ? 1 : visible.built_skip,
                  visible.built_tolerance);
  return visible.bounds;
}

Camera VolumeRenderer::default_camera(const RenderSettings& settings) {
  Impl& m = *impl_;
  const double aspect = static_cast<double>(settings.width) / settings.height;
  const TransferFunction transfer = windowed(settings.transfer, settings.window);
  const std::vector<TransferPoint>& points = transfer.points();
  const auto same_points = [&] {
    return std::equal(points.begin(), points.end(), m.framed_points.begin(), m.framed_points.end(),
                      [](const TransferPoint& a, const TransferPoint& b) {
                        return a.intensity == b.intensity && a.rgba == b.rgba;
                      });
  };
  if (!m.framed || m.framed_generation != m.store.generation() || m.framed_aspect != aspect ||
      !same_points()) {
    m.framed = framed_camera(framing_content(m.store, m.store.live_layers(), transfer), aspect);
    m.framed_generation = m.store.generation();
    m.framed_points = points;
    m.framed_aspect = aspect;
  }
  return *m.framed;
}

namespace {

// The settings the volume is rendered with: the output's at render_scale of its size (the
// outlines' blur radius in the smaller pixels); the output's own at scale 1.
RenderSettings render_scaled(const RenderSettings& settings) {
  RenderSettings inner = settings;
  inner.width = render_width(settings);
  inner.height = render_height(settings);
  if (inner.width != settings.width || inner.height != settings.height) {
    inner.outlines.scale_px *= static_cast<double>(inner.height) / settings.height;
  }
  return inner;
}

}  // namespace

io::RgbaImage VolumeRenderer::render(const RenderSettings& output) {
  ECHOSLICE_ASSERT(output.width > 0 && output.height > 0, "a frame has pixels");
  ECHOSLICE_ASSERT(output.skip >= 1, "scan skipping k is at least 1");
  ECHOSLICE_ASSERT(
      output.render_scale > 0.0 && output.render_scale <= 1.0 && output.max_planes.value_or(1) >= 1,
      "a frame's quality lies within the budget's ladder");
  Impl& m = *impl_;
  // The volume's passes see `settings`, scaled; the composite, the readback and the
  // measures the output's size.
  const RenderSettings settings = render_scaled(output);
  m.visible.rebuild(m.store, settings.skip, settings.skip_tolerance_m);
  const bool outlined = settings.outlines.enabled;
  m.visible.upload(m.store, windowed(settings.transfer, settings.window),
                   settings.compositing == Compositing::AlphaBlend,
                   outlined ? std::optional<double>(settings.outlines.threshold) : std::nullopt);
  m.ensure_targets(output, settings);

  const FrameScene scene{
      m.visible.bounds,
      m.visible.origin,
      static_cast<std::uint32_t>(m.visible.drawn),
      m.store.empty() ? 0.0 : resolution_m(m.store.newest()),
      m.visible.visible_corners,
      output.camera ? std::nullopt : std::optional<Camera>(default_camera(output)),
      static_cast<double>(output.width) / output.height};
  FramePlan& plan = m.plan;
  plan_frame(
      settings, scene,
      [&](const Light& light, double spacing) -> const OcclusionKernel& {
        return m.shading.kernel_for(light, spacing);
      },
      plan);
  if (plan.planes > 0) m.slices.upload_work_list(plan.work);
  m.stats = {plan.planes,
             plan.spacing,
             static_cast<std::uint32_t>(m.visible.drawn),
             m.visible.transparent,
             m.visible.built_prisms,
             m.visible.built_unsplit,
             static_cast<std::uint32_t>(plan.work.size())};
  m.stats.mixed_face_hexahedra = m.visible.drawn_mixed_faces;
  m.stats.configured_planes = plan.configured_planes;

  m.world_to_clip =
      plan.projection * plan.view * glm::translate(glm::dmat4(1.0), -m.visible.origin);
  m.slices.begin_accumulation(settings);
  if (outlined) {
    ECHOSLICE_ASSERT(settings.outlines.bands >= 1 && settings.outlines.bands <= kMaxBands &&
                         settings.outlines.band_duration_s > 0.0 &&
                         settings.outlines.scale_px >= 0.0 && settings.outlines.scale_px <= 64.0,
                     "outline settings are validated with the configuration");
    m.outlines.ensure(settings.width, settings.height);
    m.slices.select_targets(m.slices.framebuffer(), false, m.outlines.membership.texture.get());
    const float none[4] = {0.0f, -1.0f, 0.0f, 0.0f};
    glClearNamedFramebufferfv(m.slices.framebuffer(), GL_COLOR, 2, none);
  } else {
    m.slices.select_targets(m.slices.framebuffer(), false, 0);
  }
  m.outlines.rect = {0, 0, 0, 0};  // nothing outlined unless the passes run
  if (plan.planes == 0 || plan.work.empty()) return m.finish(output);

  // The slice program's frame values (SliceFrame); shading adds its own before the upload.
  SliceFrame frame = slice_frame_values(settings, plan, m.store_gl, m.store.capacity());
  const SliceInputs inputs{.store = m.store_gl,
                           .visible = m.visible,
                           .back_to_front = plan.back_to_front,
                           .overwrite = settings.compositing == Compositing::Overwrite,
                           .outlined = outlined,
                           .empty_vao = m.empty_vao.get()};
  if (!plan.shaded) {
    m.slices.draw(inputs, SliceVariant::for_drawn(m.visible, m.store_gl, false, outlined), frame,
                  plan.work.size());
    if (outlined) m.outlines.run(settings, plan.frame_rect, m.empty_vao.get());
    return m.finish(output);
  }

  // Multidirectional occlusion shading (docs/rendering.md, "Shading"): steps of `per_step`
  // planes; before each, the occlusion O of the previous step is blurred by the steps'
  // G_ε into B; the step's planes are shaded by λ = 1 / (1 + B) and their opacity summed;
  // then O = B + that opacity. O lives on a grid that drifts with the light.
  ShadingPass& shading = m.shading;
  shading.ensure(settings.width, settings.height, m.slices.accumulation(), m.slices.depth());
  shading.upload_shadow_table(settings.shadows.transfer);
  const ShadingPlan& grid = *plan.shading;
  shading.ensure_occlusion_grid(static_cast<std::uint32_t>(grid.grid_width),
                                static_cast<std::uint32_t>(grid.grid_height));
  m.stats.shadow_steps = grid.steps;
  m.stats.planes_per_step = grid.planes_per_step;
  m.stats.shadow_grid_width = static_cast<std::uint32_t>(grid.grid_width);
  m.stats.shadow_grid_height = static_cast<std::uint32_t>(grid.grid_height);
  m.slices.select_targets(shading.shaded_fbo.get(), true,
                          outlined ? m.outlines.membership.texture.get() : 0);
  shading.add_to_slice_frame(settings, plan, frame);
  const GLuint slice =
      m.slices.use_program(SliceVariant::for_drawn(m.visible, m.store_gl, true, outlined), frame);
  shading.run(settings, plan, plan.frame_rect, slice, m.empty_vao.get(),
              [&] { m.slices.bind_state(inputs); });
  glDisable(GL_SCISSOR_TEST);
  glViewport(0, 0, static_cast<GLsizei>(settings.width), static_cast<GLsizei>(settings.height));
  if (outlined) m.outlines.run(settings, plan.frame_rect, m.empty_vao.get());
  return m.finish(output);
}

void VolumeRenderer::render_async(const RenderSettings& settings) {
  Impl& m = *impl_;
  ECHOSLICE_ASSERT(m.composite.readback().in_flight() < detail::AsyncReadback::kSlots,
                   "collect a frame before rendering a third");
  m.read_async = true;
  try {
    (void)render(settings);
  } catch (...) {
    m.read_async = false;
    throw;
  }
  m.read_async = false;
}

bool VolumeRenderer::frame_ready() { return impl_->composite.readback().ready(); }

std::uint32_t VolumeRenderer::frames_in_flight() const {
  return impl_->composite.readback().in_flight();
}

std::optional<io::RgbaImage> VolumeRenderer::collect_frame() {
  Impl& m = *impl_;
  std::optional<io::RgbaImage> image = m.composite.readback().collect();
  if (!image) return std::nullopt;
  const std::optional<MeasureFrame> measures = std::move(m.pending_measures.front());
  m.pending_measures.pop_front();
  if (measures) m.draw_frame_measures(*image, *measures);
  return image;
}

io::RgbaImage VolumeRenderer::render_floor(const RenderSettings& settings,
                                           std::uint64_t covered_pixels) {
  Impl& m = *impl_;
  ECHOSLICE_ASSERT(settings.render_scale == 1.0, "the floor is of the full-size frame");
  m.ensure_targets(settings, settings);
  // A quad of the viewport's aspect with `covered_pixels` pixels.
  const double fraction =
      std::min(1.0, static_cast<double>(covered_pixels) /
                        (static_cast<double>(settings.width) * settings.height));
  m.slices.draw_floor(settings, static_cast<float>(std::sqrt(fraction)), m.stats.planes, m.store_gl,
                      m.empty_vao.get());
  return m.finish(settings, false);
}

std::optional<MeasureFrame> VolumeRenderer::Impl::frame_measures(const RenderSettings& settings) {
  const MeasureSettings& ms = settings.measures;
  const bool legend = ms.legend && settings.outlines.enabled;
  const bool labels = settings.outlines.enabled && !ms.school_labels.empty();
  if (!legend && !labels && !ms.depth_axis && !ms.grid && !settings.colour_scale) {
    return std::nullopt;
  }
  MeasureFrame frame;
  if (settings.colour_scale) {
    frame.colour_scale =
        render::colour_scale(windowed(settings.transfer, settings.window), settings.window,
                             store.empty() ? std::nullopt : store.newest().metadata.db);
  }
  frame.world_to_clip = world_to_clip;
  frame.bounds = visible.bounds;
  if (!store.empty()) {
    const double newest_time = store.newest().timestamp_s;
    for (std::uint32_t layer : store.live_layers()) {
      const auto& scan = store.layer(layer);
      frame.track.push_back({glm::dvec3(scan.pose[3]), newest_time - scan.timestamp_s});
    }
  }
  frame.bands = settings.outlines.bands;
  frame.band_duration_s = settings.outlines.band_duration_s;
  frame.band_colours = settings.outlines.band_colours.empty()
                           ? default_band_colours(settings.outlines.bands)
                           : settings.outlines.band_colours;
  frame.legend = legend;
  if (labels) frame.school_labels = ms.school_labels;
  frame.depth_axis = ms.depth_axis;
  if (ms.grid && !visible.bounds.empty()) {
    frame.grid_depth_m =
        ms.grid_depth_m.value_or(-0.5 * (visible.bounds.min.z + visible.bounds.max.z));
  }
  return frame;
}

void VolumeRenderer::Impl::draw_frame_measures(io::RgbaImage& image, const MeasureFrame& frame) {
  if (!draw_measures(image, frame)) {
    throw std::runtime_error(
        fmt::format("cannot load the labels' font {} (install "
                    "fonts-dejavu-core)",
                    measure_font_path()));
  }
}

}  // namespace echoslice::render
