#include "echoslice/render/volume_renderer.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <deque>
#include <stdexcept>
#include <variant>

#include <fmt/format.h>
#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/type_ptr.hpp>

#include "bindings.h"
#include "echoslice/io/core/assert.hpp"
#include "echoslice/reconstruction/hexahedron.hpp"
#include "echoslice/reconstruction/scan_pairing.hpp"
#include "echoslice/reconstruction/store_admission.hpp"
#include "echoslice/render/core/frame_plan.hpp"
#include "echoslice/render/core/measures.hpp"
#include "gl/async_readback.hpp"
#include "gl/shader_program.hpp"
#include "volume/outline_pass.hpp"
#include "volume/scan_store_gl.hpp"
#include "volume/shading_pass.hpp"
#include "volume/slice_frame.hpp"
#include "volume/visible_set.hpp"

namespace echoslice::render {

namespace {

using namespace detail;

// The slice shaders' compile-time features (#defines). llvmpipe runs both sides of a
// branch, masked, even where every fragment takes the same side, so code a frame cannot
// reach is left out rather than branched around: the two-face sampling alone cost ~40 % of
// every frame (docs/performance.md).
struct SliceVariant {
  static constexpr std::size_t kCount = 32;
  bool shadows = false;
  bool outlines = false;
  bool mixed_faces = false;      // a drawn pair joins faces of different geometry or size
  bool fan_faces = false;        // a drawn face is a fan
  bool cartesian_faces = false;  // a drawn face is Cartesian

  std::size_t index() const {
    return (shadows ? 1u : 0u) | (outlines ? 2u : 0u) | (mixed_faces ? 4u : 0u) |
           (fan_faces ? 8u : 0u) | (cartesian_faces ? 16u : 0u);
  }
  std::vector<std::string> defines() const {
    std::vector<std::string> defines = {"SLICE"};  // common.glsl's SliceFrame block
    if (shadows) defines.push_back("SHADOWS");
    if (outlines) defines.push_back("OUTLINES");
    if (mixed_faces) defines.push_back("MIXED_FACES");
    if (fan_faces) defines.push_back("FAN_FACES");
    if (cartesian_faces) defines.push_back("CARTESIAN_FACES");
    return defines;
  }
};

// The finest in-plane sample spacing of a scan: the default distance between planes.
double resolution_m(const reconstruction::StoredScan& scan) {
  if (const auto* g = std::get_if<io::CartesianGeometry>(&scan.geometry)) {
    return std::min(g->spacing_m[0], g->spacing_m[1]);
  }
  const auto& f = std::get<io::FanGeometry>(scan.geometry);
  return (f.range_stop_m - f.range_start_m) / scan.height;
}

glm::mat4 to_float(const glm::dmat4& m) { return glm::mat4(m); }

}  // namespace

struct VolumeRenderer::Impl {
  reconstruction::ScanStore store;
  ScanStoreGL store_gl;

  VisibleSet visible;  // the hexahedra drawn, and the transfer table
  GLBuffer work_list;
  FramePlan plan;  // the last frame's, its vectors reused

  // Slice programs by SliceVariant::index(), built on first use.
  std::array<GLProgram, SliceVariant::kCount> slice_programs;
  GLProgram composite_program;
  GLProgram floor_program;
  GLVertexArray empty_vao = create_vertex_array();

  GLFramebuffer accumulation_fbo;
  GLTexture accumulation;
  GLTexture depth;
  GLFramebuffer output_fbo;
  GLTexture output;
  std::uint32_t fbo_width = 0;
  std::uint32_t fbo_height = 0;

  ShadingPass shading;  // occlusion shading's targets and passes

  FrameStats stats;

  // Binds the accumulation buffer, cleared, for a frame of the settings' size.
  void begin_accumulation(const RenderSettings& settings) {
    glViewport(0, 0, static_cast<GLsizei>(settings.width), static_cast<GLsizei>(settings.height));
    glBindFramebuffer(GL_FRAMEBUFFER, accumulation_fbo.get());
    const float clear_colour[4] = {0.0f, 0.0f, 0.0f, 0.0f};
    glClearNamedFramebufferfv(accumulation_fbo.get(), GL_COLOR, 0, clear_colour);
    const float clear_depth = 1.0f;
    glClearNamedFramebufferfv(accumulation_fbo.get(), GL_DEPTH, 0, &clear_depth);
  }

  // Front to back, premultiplied: dst += (1 − dst.a)·src (the under operator).
  static void enable_under_blending() {
    glEnable(GL_BLEND);
    glBlendEquation(GL_FUNC_ADD);
    glBlendFuncSeparate(GL_ONE_MINUS_DST_ALPHA, GL_ONE, GL_ONE_MINUS_DST_ALPHA, GL_ONE);
  }

  // The accumulated frame over the background into RGBA8, read back (row 0 at the top).
  io::RgbaImage composite_and_read(const RenderSettings& settings, bool measures = true);
  glm::dmat4 world_to_clip{1.0};  // of the frame being rendered, absolute world coordinates
  std::optional<MeasureFrame> frame_measures(const RenderSettings& settings);
  void draw_frame_measures(io::RgbaImage& image, const MeasureFrame& frame);

  // render_async(): composite_and_read starts a readback instead of reading; each frame in
  // flight keeps its measures, taken when it was rendered.
  bool read_async = false;
  AsyncReadback readback;
  std::deque<std::optional<MeasureFrame>> pending_measures;

  Impl(std::uint32_t capacity, std::optional<double> ttl, std::uint32_t tile_grid)
      : store(capacity, ttl, tile_grid) {
    composite_program = build_program(
        {{GL_VERTEX_SHADER, "fullscreen.vert"}, {GL_FRAGMENT_SHADER, "composite.frag"}});
    floor_program =
        build_program({{GL_VERTEX_SHADER, "floor.vert"}, {GL_FRAGMENT_SHADER, "floor.frag"}});
  }

  void ensure_framebuffers(std::uint32_t width, std::uint32_t height) {
    if (width == fbo_width && height == fbo_height && accumulation_fbo) return;
    const auto w = static_cast<GLsizei>(width);
    const auto h = static_cast<GLsizei>(height);
    accumulation = create_texture(GL_TEXTURE_2D);
    glTextureStorage2D(accumulation.get(), 1, GL_RGBA32F, w, h);
    depth = create_texture(GL_TEXTURE_2D);
    glTextureStorage2D(depth.get(), 1, GL_DEPTH_COMPONENT32F, w, h);
    accumulation_fbo = create_framebuffer();
    glNamedFramebufferTexture(accumulation_fbo.get(), GL_COLOR_ATTACHMENT0, accumulation.get(), 0);
    glNamedFramebufferTexture(accumulation_fbo.get(), GL_DEPTH_ATTACHMENT, depth.get(), 0);
    output = create_texture(GL_TEXTURE_2D);
    glTextureStorage2D(output.get(), 1, GL_RGBA8, w, h);
    output_fbo = create_framebuffer();
    glNamedFramebufferTexture(output_fbo.get(), GL_COLOR_ATTACHMENT0, output.get(), 0);
    for (GLuint fbo : {accumulation_fbo.get(), output_fbo.get()}) {
      const GLenum status = glCheckNamedFramebufferStatus(fbo, GL_FRAMEBUFFER);
      ECHOSLICE_ASSERT(status == GL_FRAMEBUFFER_COMPLETE, "framebuffer incomplete");
    }
    fbo_width = width;
    fbo_height = height;
  }

  // One upload a frame; orphaned, so that a frame still in flight keeps its values.
  GLBuffer slice_frame_buffer;
  void upload_slice_frame(const SliceFrame& frame) {
    if (!slice_frame_buffer) slice_frame_buffer = create_buffer();
    glNamedBufferData(slice_frame_buffer.get(), sizeof(SliceFrame), &frame, GL_STREAM_DRAW);
    glBindBufferBase(GL_UNIFORM_BUFFER, ECHOSLICE_SLICE_FRAME_BINDING, slice_frame_buffer.get());
  }

  // The variant the drawn hexahedra need, with or without shadows and outlines.
  SliceVariant slice_variant(bool shadows, bool outlined) const {
    return {shadows, outlined, visible.drawn_mixed_faces > 0, visible.drawn_fan_faces,
            visible.drawn_cartesian_faces};
  }

  GLuint slice_program_for(const SliceVariant& variant) {
    GLProgram& program = slice_programs[variant.index()];
    if (!program) {
      program = build_program({{GL_VERTEX_SHADER, "slice.vert"},
                               {GL_GEOMETRY_SHADER, "slice.geom"},
                               {GL_FRAGMENT_SHADER, "slice.frag"}},
                              variant.defines());
      check_slice_frame_layout(program.get());
    }
    return program.get();
  }

  OutlinePass outlines;  // temporal outlines' targets and passes
  // The frame's rectangle where the bounds project (x0, y0, x1, y1), set by render().
  std::array<GLint, 4> frame_rect{0, 0, 0, 0};
  // Which targets the slices write: colour always, the step's opacity when shaded,
  // membership when outlined.
  void select_slice_targets(GLuint fbo, bool shaded, bool outlined) {
    if (outlined) {
      glNamedFramebufferTexture(fbo, GL_COLOR_ATTACHMENT2, outlines.membership.texture.get(), 0);
    }
    const GLenum buffers[3] = {GL_COLOR_ATTACHMENT0,
                               shaded ? GLenum{GL_COLOR_ATTACHMENT1} : GLenum{GL_NONE},
                               outlined ? GLenum{GL_COLOR_ATTACHMENT2} : GLenum{GL_NONE}};
    glNamedFramebufferDrawBuffers(fbo, outlined ? 3 : (shaded ? 2 : 1), buffers);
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
                               std::uint32_t tile_grid)
    : impl_((check_capacity(capacity),
             std::make_unique<Impl>(capacity, time_to_live_s, tile_grid))) {}

VolumeRenderer::~VolumeRenderer() = default;

namespace {

io::Status storable(const reconstruction::ScanStore& store, const io::Scan& scan,
                    std::uint32_t side) {
  std::optional<reconstruction::NewestScan> newest;
  if (!store.empty()) newest = {store.newest().sequence, store.newest().timestamp_s};
  return reconstruction::admissible(scan, side, newest);
}

}  // namespace

io::Status VolumeRenderer::insert(const io::Scan& scan) {
  if (io::Status ok = storable(impl_->store, scan, largest_scan_side()); !ok) return ok;
  const reconstruction::LayerUpload upload = impl_->store.insert(scan);
  impl_->store_gl.upload(scan, upload, impl_->store);
  return io::Success{};
}

std::vector<io::Status> VolumeRenderer::insert_batch(const std::vector<io::Scan>& scans) {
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

io::RgbaImage VolumeRenderer::render(const RenderSettings& settings) {
  ECHOSLICE_ASSERT(settings.width > 0 && settings.height > 0, "a frame has pixels");
  ECHOSLICE_ASSERT(settings.skip >= 1, "scan skipping k is at least 1");
  Impl& m = *impl_;
  m.visible.rebuild(m.store, settings.skip, settings.skip_tolerance_m);
  const bool outlined = settings.outlines.enabled;
  m.visible.upload(m.store, settings.transfer, settings.compositing == Compositing::AlphaBlend,
                   outlined ? std::optional<double>(settings.outlines.threshold) : std::nullopt);
  m.ensure_framebuffers(settings.width, settings.height);

  const FrameScene scene{
      m.visible.bounds, m.visible.origin, static_cast<std::uint32_t>(m.visible.drawn),
      m.store.empty() ? 0.0 : resolution_m(m.store.newest()), m.visible.visible_corners};
  FramePlan& plan = m.plan;
  plan_frame(
      settings, scene,
      [&](const Light& light, double spacing) -> const OcclusionKernel& {
        return m.shading.kernel_for(light, spacing);
      },
      plan);
  const double aspect = plan.aspect;
  const glm::dmat4& view = plan.view;
  const glm::dmat4& projection = plan.projection;
  const bool perspective = plan.perspective;
  const double spacing = plan.spacing;
  const std::uint32_t planes = plan.planes;
  const bool shaded = plan.shaded;
  const bool back_to_front = plan.back_to_front;
  if (planes > 0) {
    if (!m.work_list) m.work_list = create_buffer();
    glNamedBufferData(m.work_list.get(),
                      static_cast<GLsizeiptr>(std::max<std::size_t>(plan.work.size(), 1) * 8),
                      plan.work.empty() ? nullptr : plan.work.data(), GL_STREAM_DRAW);
  }
  m.stats = {planes,
             spacing,
             static_cast<std::uint32_t>(m.visible.drawn),
             m.visible.transparent,
             m.visible.built_prisms,
             m.visible.built_unsplit,
             static_cast<std::uint32_t>(plan.work.size())};
  m.stats.mixed_face_hexahedra = m.visible.drawn_mixed_faces;

  m.world_to_clip = projection * view * glm::translate(glm::dmat4(1.0), -m.visible.origin);
  m.begin_accumulation(settings);
  if (outlined) {
    ECHOSLICE_ASSERT(settings.outlines.bands >= 1 && settings.outlines.bands <= kMaxBands &&
                         settings.outlines.band_duration_s > 0.0 &&
                         settings.outlines.scale_px >= 0.0 && settings.outlines.scale_px <= 64.0,
                     "outline settings are validated with the configuration");
    m.outlines.ensure(settings.width, settings.height);
    m.select_slice_targets(m.accumulation_fbo.get(), false, true);
    const float none[4] = {0.0f, -1.0f, 0.0f, 0.0f};
    glClearNamedFramebufferfv(m.accumulation_fbo.get(), GL_COLOR, 2, none);
  } else {
    m.select_slice_targets(m.accumulation_fbo.get(), false, false);
  }
  m.outlines.rect = {0, 0, 0, 0};  // nothing outlined unless the passes run
  if (planes == 0 || plan.work.empty()) return m.composite_and_read(settings);

  const double tan_half = plan.tan_half_fov;
  m.frame_rect = plan.frame_rect;
  // The slice program's frame values (SliceFrame); shading adds its own before the upload.
  SliceFrame frame;
  frame.view_projection = to_float(projection * view);
  frame.view = to_float(view);
  frame.texture_size = {static_cast<float>(m.store_gl.width()),
                        static_cast<float>(m.store_gl.height()),
                        static_cast<float>(m.store_gl.layer_count())};
  frame.first_depth = static_cast<float>(plan.first_depth());
  frame.viewport = {static_cast<float>(settings.width), static_cast<float>(settings.height)};
  frame.tan_half_fov = {static_cast<float>(tan_half * aspect), static_cast<float>(tan_half)};
  frame.spacing = static_cast<float>(spacing);
  frame.plane_count = static_cast<std::int32_t>(planes);
  frame.back_to_front = back_to_front ? 1u : 0u;
  frame.layers = static_cast<std::int32_t>(m.store.capacity());
  frame.spacing_ratio = static_cast<float>(spacing / settings.transfer.reference_spacing_m());
  frame.perspective = perspective ? 1u : 0u;
  frame.overwrite = settings.compositing == Compositing::Overwrite ? 1u : 0u;
  frame.threshold = static_cast<float>(settings.outlines.threshold);
  frame.outline_window =
      static_cast<float>(settings.outlines.bands * settings.outlines.band_duration_s);
  auto use_slice_program = [&](GLuint program) {
    m.upload_slice_frame(frame);
    glUseProgram(program);
  };
  auto set_slice_state = [&]() {
    m.store_gl.bind(ECHOSLICE_VOLUME_UNIT, ECHOSLICE_LAYERS_BINDING);
    glBindTextureUnit(ECHOSLICE_TRANSFER_UNIT, m.visible.transfer.get());
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, ECHOSLICE_HEXAHEDRA_BINDING,
                     m.visible.hexahedra.get());
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, ECHOSLICE_WORK_LIST_BINDING, m.work_list.get());
    glEnablei(GL_BLEND, 0);
    glBlendEquationi(0, GL_FUNC_ADD);
    if (back_to_front) {  // premultiplied over: dst = src + (1 − src.a)·dst
      glBlendFuncSeparatei(0, GL_ONE, GL_ONE_MINUS_SRC_ALPHA, GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
    } else {  // under: dst += (1 − dst.a)·src
      glBlendFuncSeparatei(0, GL_ONE_MINUS_DST_ALPHA, GL_ONE, GL_ONE_MINUS_DST_ALPHA, GL_ONE);
    }
    if (settings.compositing == Compositing::Overwrite) {
      glEnable(GL_DEPTH_TEST);
      glDepthFunc(GL_LESS);
      glDepthMask(GL_TRUE);
    } else {
      glDisable(GL_DEPTH_TEST);
    }
    if (outlined) {  // membership and the newest stamp along the ray
      glEnablei(GL_BLEND, 2);
      glBlendEquationi(2, GL_MAX);
      glBlendFunci(2, GL_ONE, GL_ONE);
    }
    glBindVertexArray(m.empty_vao.get());
  };

  if (!shaded) {
    use_slice_program(m.slice_program_for(m.slice_variant(false, outlined)));
    set_slice_state();
    // One draw call for the frame, in compositing order.
    glDrawArrays(GL_POINTS, 0, static_cast<GLsizei>(plan.work.size()));
    glDisable(GL_BLEND);
    glDisable(GL_DEPTH_TEST);
    if (outlined) m.outlines.run(settings, m.frame_rect, m.empty_vao.get());
    return m.composite_and_read(settings);
  }

  // Multidirectional occlusion shading (docs/rendering.md, "Shading"): steps of `per_step`
  // planes; before each, the occlusion O of the previous step is blurred by the steps'
  // G_ε into B; the step's planes are shaded by λ = 1 / (1 + B) and their opacity summed;
  // then O = B + that opacity. O lives on a grid that drifts with the light.
  ShadingPass& shading = m.shading;
  shading.ensure(settings.width, settings.height, m.accumulation.get(), m.depth.get());
  shading.upload_shadow_table(settings.shadows.transfer);
  const ShadingPlan& grid = *plan.shading;
  shading.ensure_occlusion_grid(static_cast<std::uint32_t>(grid.grid_width),
                                static_cast<std::uint32_t>(grid.grid_height));
  m.stats.shadow_steps = grid.steps;
  m.stats.planes_per_step = grid.planes_per_step;
  m.stats.shadow_grid_width = static_cast<std::uint32_t>(grid.grid_width);
  m.stats.shadow_grid_height = static_cast<std::uint32_t>(grid.grid_height);
  m.select_slice_targets(shading.shaded_fbo.get(), true, outlined);
  const GLuint slice = m.slice_program_for(m.slice_variant(true, outlined));
  shading.add_to_slice_frame(settings, plan, frame);
  use_slice_program(slice);
  shading.run(settings, plan, m.frame_rect, slice, m.empty_vao.get(), set_slice_state);
  glDisable(GL_SCISSOR_TEST);
  glViewport(0, 0, static_cast<GLsizei>(settings.width), static_cast<GLsizei>(settings.height));
  if (outlined) m.outlines.run(settings, m.frame_rect, m.empty_vao.get());
  return m.composite_and_read(settings);
}

void VolumeRenderer::render_async(const RenderSettings& settings) {
  Impl& m = *impl_;
  ECHOSLICE_ASSERT(m.readback.in_flight() < detail::AsyncReadback::kSlots,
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

bool VolumeRenderer::frame_ready() { return impl_->readback.ready(); }

std::uint32_t VolumeRenderer::frames_in_flight() const { return impl_->readback.in_flight(); }

std::optional<io::RgbaImage> VolumeRenderer::collect_frame() {
  Impl& m = *impl_;
  std::optional<io::RgbaImage> image = m.readback.collect();
  if (!image) return std::nullopt;
  const std::optional<MeasureFrame> measures = std::move(m.pending_measures.front());
  m.pending_measures.pop_front();
  if (measures) m.draw_frame_measures(*image, *measures);
  return image;
}

io::RgbaImage VolumeRenderer::render_floor(const RenderSettings& settings,
                                           std::uint64_t covered_pixels) {
  Impl& m = *impl_;
  m.ensure_framebuffers(settings.width, settings.height);
  m.begin_accumulation(settings);
  const auto w = static_cast<GLsizei>(settings.width);
  const auto h = static_cast<GLsizei>(settings.height);
  // A quad of the viewport's aspect with `covered_pixels` pixels.
  const double fraction =
      std::min(1.0, static_cast<double>(covered_pixels) / (static_cast<double>(w) * h));
  const float half = static_cast<float>(std::sqrt(fraction));
  GLuint program = m.floor_program.get();
  glUseProgram(program);
  glUniform2f(glGetUniformLocation(program, "u_half_extent"), half, half);
  glUniform1i(glGetUniformLocation(program, "u_plane_count"),
              static_cast<GLint>(std::max(m.stats.planes, 1u)));
  glUniform1i(glGetUniformLocation(program, "u_volume"), 0);
  m.store_gl.bind(ECHOSLICE_VOLUME_UNIT, ECHOSLICE_LAYERS_BINDING);
  Impl::enable_under_blending();
  glBindVertexArray(m.empty_vao.get());
  glDrawArraysInstanced(GL_TRIANGLE_STRIP, 0, 4, static_cast<GLsizei>(m.stats.planes));
  glDisable(GL_BLEND);
  return m.composite_and_read(settings, false);
}

std::optional<MeasureFrame> VolumeRenderer::Impl::frame_measures(const RenderSettings& settings) {
  const MeasureSettings& ms = settings.measures;
  const bool legend = ms.legend && settings.outlines.enabled;
  if (!legend && !ms.depth_axis && !ms.grid) return std::nullopt;
  MeasureFrame frame;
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

io::RgbaImage VolumeRenderer::Impl::composite_and_read(const RenderSettings& settings,
                                                       bool measures) {
  Impl& m = *this;
  const auto w = static_cast<GLsizei>(settings.width);
  const auto h = static_cast<GLsizei>(settings.height);
  glBindFramebuffer(GL_FRAMEBUFFER, m.output_fbo.get());
  const bool outlined = settings.outlines.enabled && m.outlines.composite_program;
  const GLuint program = outlined ? m.outlines.composite_program.get() : m.composite_program.get();
  glUseProgram(program);
  glUniform1i(glGetUniformLocation(program, "u_accumulated"), 0);
  glUniform3f(glGetUniformLocation(program, "u_background"),
              static_cast<float>(settings.background.r), static_cast<float>(settings.background.g),
              static_cast<float>(settings.background.b));
  glBindTextureUnit(0, m.accumulation.get());
  if (outlined) {
    glUniform1i(glGetUniformLocation(program, "u_membership"), 1);
    glUniform1i(glGetUniformLocation(program, "u_blurred"), 2);
    glUniform1i(glGetUniformLocation(program, "u_dilated"), 3);
    glUniform1i(glGetUniformLocation(program, "u_bands"), 4);
    glUniform1i(glGetUniformLocation(program, "u_band_count"),
                static_cast<GLint>(settings.outlines.bands));
    glUniform4i(glGetUniformLocation(program, "u_outline_rect"), m.outlines.rect[0],
                m.outlines.rect[1], m.outlines.rect[2], m.outlines.rect[3]);
    glBindTextureUnit(1, m.outlines.membership.texture.get());
    glBindTextureUnit(2, m.outlines.blurred.texture.get());
    glBindTextureUnit(3, m.outlines.dilated.texture.get());
    glBindTextureUnit(4, m.outlines.band_table.get());
  }
  glBindVertexArray(m.empty_vao.get());
  glDrawArrays(GL_TRIANGLES, 0, 3);

  if (m.read_async) {
    // The measures are drawn on the CPU after the readback, from the store as it is now.
    m.pending_measures.push_back(measures ? m.frame_measures(settings) : std::nullopt);
    m.readback.start(m.output_fbo.get(), settings.width, settings.height);
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    return {};
  }
  io::RgbaImage image;
  image.width = settings.width;
  image.height = settings.height;
  image.pixels.resize(std::size_t{settings.width} * settings.height * 4);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadPixels(0, 0, w, h, GL_RGBA, GL_UNSIGNED_BYTE, image.pixels.data());
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  // GL's row 0 is the bottom; images have row 0 at the top.
  const std::size_t row = std::size_t{settings.width} * 4;
  for (std::uint32_t y = 0; y < settings.height / 2; ++y) {
    std::swap_ranges(
        image.pixels.begin() + static_cast<std::ptrdiff_t>(y * row),
        image.pixels.begin() + static_cast<std::ptrdiff_t>((y + 1) * row),
        image.pixels.begin() + static_cast<std::ptrdiff_t>((settings.height - 1 - y) * row));
  }
  if (measures) {
    if (const auto frame = m.frame_measures(settings)) m.draw_frame_measures(image, *frame);
  }
  return image;
}

}  // namespace echoslice::render
