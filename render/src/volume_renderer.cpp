#include "echoslice/render/volume_renderer.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>

#include <fmt/format.h>

#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/type_ptr.hpp>

#include "echoslice/io/assert.hpp"
#include "echoslice/reconstruction/hexahedron.hpp"
#include "echoslice/reconstruction/scan_pairing.hpp"
#include "scan_store_gl.hpp"
#include "shader_program.hpp"

namespace echoslice::render {

namespace {

using namespace detail;

constexpr GLuint kHexahedraBinding = 0;
constexpr GLuint kLayersBinding = 1;
constexpr GLuint kWorkListBinding = 2;
constexpr std::uint32_t kMaxPlanes = 8192;

// std430 image of the shaders' `Hexahedron` (common.glsl).
struct HexahedronRecord {
  std::array<std::array<float, 4>, 8> corner;
  std::array<std::array<float, 4>, 4> plane;
  std::array<std::int32_t, 4> info;
  std::array<float, 4> tile;
};
static_assert(sizeof(HexahedronRecord) == 14 * 16);

bool alike(const reconstruction::StoredScan& a, const reconstruction::StoredScan& b) {
  return a.width == b.width && a.height == b.height && a.geometry == b.geometry &&
         a.valid == b.valid;
}

// The finest in-plane sample spacing of a scan: the default distance between planes.
double resolution_m(const reconstruction::StoredScan& scan) {
  if (const auto* g = std::get_if<io::CartesianGeometry>(&scan.geometry)) {
    return std::min(g->spacing_m[0], g->spacing_m[1]);
  }
  const auto& f = std::get<io::FanGeometry>(scan.geometry);
  return (f.range_stop_m - f.range_start_m) / scan.height;
}

glm::mat4 to_float(const glm::dmat4& m) { return glm::mat4(m); }

bool same_points(const std::vector<TransferPoint>& a, const std::vector<TransferPoint>& b) {
  return std::equal(a.begin(), a.end(), b.begin(), b.end(),
                    [](const TransferPoint& p, const TransferPoint& q) {
                      return p.intensity == q.intensity && p.rgba == q.rgba;
                    });
}

}  // namespace

struct VolumeRenderer::Impl {
  reconstruction::ScanStore store;
  ScanStoreGL store_gl;

  // Hexahedra, rebuilt only when the stored set or the skipping changes.
  GLBuffer hexahedra;
  std::vector<reconstruction::Hexahedron> built;
  std::uint64_t built_generation = ~0ull;
  std::uint32_t built_skip = 0;
  std::optional<double> built_tolerance;
  std::uint32_t built_prisms = 0;
  std::uint32_t built_unsplit = 0;
  io::Aabb bounds;
  glm::dvec3 origin{0.0};  // frame origin: float positions stay precise far from (0, 0, 0)

  // Transfer-function culling, redone when the function or the hexahedra change.
  std::vector<float> table;
  std::optional<std::vector<TransferPoint>> table_points;
  double table_spacing = 0.0;
  GLTexture transfer = create_texture(GL_TEXTURE_1D);
  GLsizei drawn = 0;
  std::uint32_t transparent = 0;
  bool cull_valid = false;
  bool culled = false;

  // Eye-space corners of the visible hexahedra are not kept; their world corners are, to
  // bucket them by plane each frame.
  std::vector<std::array<glm::dvec3, 8>> visible_corners;
  GLBuffer work_list;
  std::vector<std::array<std::uint32_t, 2>> work;

  GLProgram slice_program;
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
  io::RgbaImage composite_and_read(const RenderSettings& settings);

  Impl(std::uint32_t capacity, std::optional<double> ttl, std::uint32_t tile_grid)
      : store(capacity, ttl, tile_grid) {
    slice_program = build_program({{GL_VERTEX_SHADER, "slice.vert"},
                                   {GL_GEOMETRY_SHADER, "slice.geom"},
                                   {GL_FRAGMENT_SHADER, "slice.frag"}});
    composite_program = build_program(
        {{GL_VERTEX_SHADER, "fullscreen.vert"}, {GL_FRAGMENT_SHADER, "composite.frag"}});
    floor_program =
        build_program({{GL_VERTEX_SHADER, "floor.vert"}, {GL_FRAGMENT_SHADER, "floor.frag"}});
    glTextureStorage1D(transfer.get(), 1, GL_RGBA32F, kTransferTableSize);
    glTextureParameteri(transfer.get(), GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    glTextureParameteri(transfer.get(), GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glTextureParameteri(transfer.get(), GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
  }

  void rebuild_hexahedra(std::uint32_t skip, std::optional<double> tolerance) {
    if (built_generation == store.generation() && built_skip == skip &&
        built_tolerance == tolerance) {
      return;
    }
    const auto pairs =
        tolerance ? reconstruction::pair_scans_within(store, *tolerance, skip == 1 ? 32 : skip)
                  : reconstruction::pair_scans(store, skip);
    auto build = reconstruction::build_hexahedra(store, pairs);
    built = std::move(build.hexahedra);
    built_unsplit = build.unsplit_intersections;
    built_prisms = static_cast<std::uint32_t>(
        std::count_if(built.begin(), built.end(), [](const auto& h) { return h.prism; }));
    bounds = io::Aabb{};
    for (std::uint32_t layer : store.live_layers()) {
      const auto& scan = store.layer(layer);
      bounds.extend(
          io::geometry_bounds(scan.geometry, scan.width, scan.height, scan.valid, scan.pose));
    }
    origin = bounds.empty() ? glm::dvec3(0.0) : 0.5 * (bounds.min + bounds.max);
    built_generation = store.generation();
    built_skip = skip;
    built_tolerance = tolerance;
    cull_valid = false;
  }

  // Culling transparent hexahedra is exact only when blending: with overwrite a clear newer
  // hexahedron must still hide older ones.
  void upload_visible(const TransferFunction& transfer_function, bool cull) {
    // Tabulated and uploaded only when the function changes, not every frame.
    const bool table_changed = !table_points ||
                               table_spacing != transfer_function.reference_spacing_m() ||
                               !same_points(*table_points, transfer_function.points());
    if (table_changed) {
      table_points = transfer_function.points();
      table_spacing = transfer_function.reference_spacing_m();
      table = transfer_function.tabulate(kTransferTableSize);
      glTextureSubImage1D(transfer.get(), 0, 0, kTransferTableSize, GL_RGBA, GL_FLOAT,
                          table.data());
    }
    if (cull_valid && !table_changed && cull == culled) return;
    culled = cull;
    // Newest first, so that within a plane newer polygons are drawn first (front).
    std::vector<HexahedronRecord> records;
    records.reserve(built.size());
    visible_corners.clear();
    transparent = 0;
    for (auto it = built.rbegin(); it != built.rend(); ++it) {
      const reconstruction::Hexahedron& h = *it;
      if (cull && transfer_function.transparent_over(h.min_intensity, h.max_intensity)) {
        ++transparent;
        continue;
      }
      HexahedronRecord record{};
      std::array<glm::dvec3, 8> corners;
      for (int i = 0; i < 8; ++i) {
        const glm::dvec3 p = reconstruction::vertex(h, i).world - origin;
        corners[i] = p;
        record.corner[i] = {static_cast<float>(p.x), static_cast<float>(p.y),
                            static_cast<float>(p.z), 1.0f};
      }
      for (int i = 0; i < 4; ++i) {
        record.plane[i] = {
            static_cast<float>(h.older[i].plane.x), static_cast<float>(h.older[i].plane.y),
            static_cast<float>(h.newer[i].plane.x), static_cast<float>(h.newer[i].plane.y)};
      }
      const bool same = alike(store.layer(h.pair.older_layer), store.layer(h.pair.newer_layer));
      record.info = {static_cast<std::int32_t>(h.pair.older_r),
                     static_cast<std::int32_t>(h.pair.newer_r), same ? 1 : 0, 0};
      // Open at the valid extent's far edges, which the valid test already closes.
      const io::PixelRect& valid = store.layer(h.pair.older_layer).valid;
      const io::PixelRect& t = h.older_tile;
      const bool last_u = t.x + t.width >= valid.x + valid.width;
      const bool last_v = t.y + t.height >= valid.y + valid.height;
      record.tile = {static_cast<float>(t.x), static_cast<float>(t.y),
                     last_u ? 1e30f : static_cast<float>(t.x + t.width),
                     last_v ? 1e30f : static_cast<float>(t.y + t.height)};
      records.push_back(record);
      visible_corners.push_back(corners);
    }
    if (!hexahedra) hexahedra = create_buffer();
    glNamedBufferData(hexahedra.get(),
                      static_cast<GLsizeiptr>(std::max<std::size_t>(records.size(), 1) *
                                              sizeof(HexahedronRecord)),
                      records.empty() ? nullptr : records.data(), GL_STATIC_DRAW);
    drawn = static_cast<GLsizei>(records.size());
    cull_valid = true;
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

io::Status VolumeRenderer::insert(const io::Scan& scan) {
  const std::uint32_t side = largest_scan_side();
  if (scan.width > side || scan.height > side) {
    return io::Error{
        fmt::format("scan {}: {}×{} pixels exceed this OpenGL's largest 3D texture side, {} "
                    "(GL_MAX_3D_TEXTURE_SIZE); not rendered",
                    scan.sequence, scan.width, scan.height, side)};
  }
  const reconstruction::LayerUpload upload = impl_->store.insert(scan);
  impl_->store_gl.upload(scan, upload, impl_->store);
  return io::Success{};
}

void VolumeRenderer::set_capacity(std::uint32_t capacity) {
  check_capacity(capacity);
  const auto moves = impl_->store.set_capacity(capacity);
  impl_->store_gl.relayout(moves, impl_->store);
}

const reconstruction::ScanStore& VolumeRenderer::store() const { return impl_->store; }
const FrameStats& VolumeRenderer::last_frame() const { return impl_->stats; }

io::Aabb VolumeRenderer::live_bounds() {
  impl_->rebuild_hexahedra(impl_->built_skip == 0 ? 1 : impl_->built_skip, impl_->built_tolerance);
  return impl_->bounds;
}

io::RgbaImage VolumeRenderer::render(const RenderSettings& settings) {
  ECHOSLICE_ASSERT(settings.width > 0 && settings.height > 0, "a frame has pixels");
  ECHOSLICE_ASSERT(settings.skip >= 1, "scan skipping k is at least 1");
  Impl& m = *impl_;
  m.rebuild_hexahedra(settings.skip, settings.skip_tolerance_m);
  m.upload_visible(settings.transfer, settings.compositing == Compositing::AlphaBlend);
  m.ensure_framebuffers(settings.width, settings.height);

  const double aspect = static_cast<double>(settings.width) / settings.height;
  const Camera camera = settings.camera.value_or(default_camera(m.bounds, aspect));
  // Everything GL sees is relative to the frame origin.
  const glm::dmat4 view = view_matrix(camera) * glm::translate(glm::dmat4(1.0), m.origin);

  // The planes span the bounds' depth range in front of the eye.
  double near_depth = 1e300, far_depth = -1e300;
  if (!m.bounds.empty()) {
    for (int corner = 0; corner < 8; ++corner) {
      const glm::dvec3 p((corner & 1) ? m.bounds.max.x : m.bounds.min.x,
                         (corner & 2) ? m.bounds.max.y : m.bounds.min.y,
                         (corner & 4) ? m.bounds.max.z : m.bounds.min.z);
      const double depth = -(view * glm::dvec4(p - m.origin, 1.0)).z;
      near_depth = std::min(near_depth, depth);
      far_depth = std::max(far_depth, depth);
    }
  }
  const bool perspective = !camera.ortho_height_m.has_value();
  const double near_clip =
      perspective ? std::max(1e-3 * std::max(far_depth, 1e-3), near_depth) : near_depth;
  const double span = far_depth - near_clip;
  double spacing = 0.0;
  std::uint32_t planes = 0;
  if (!m.bounds.empty() && m.drawn > 0 && span > 0.0) {
    if (settings.sample_spacing_m) {
      spacing = *settings.sample_spacing_m;
    } else if (settings.planes) {
      spacing = span / *settings.planes;
    } else {
      spacing = resolution_m(m.store.newest());
    }
    planes = static_cast<std::uint32_t>(std::min<double>(std::ceil(span / spacing), kMaxPlanes));
    spacing = std::max(spacing, span / kMaxPlanes);
  }
  // The (hexahedron, plane) pairs whose depth ranges overlap, plane-major and newest first:
  // the geometry shader then runs only where a polygon may come out (llvmpipe runs it on one
  // thread).
  m.work.clear();
  if (planes > 0) {
    const double first = near_clip + 0.5 * spacing;
    std::vector<std::uint32_t> begin(m.visible_corners.size()), end(m.visible_corners.size());
    std::vector<std::uint32_t> starts(planes + 1, 0);
    for (std::size_t k = 0; k < m.visible_corners.size(); ++k) {
      double lo = 1e300, hi = -1e300;
      for (const glm::dvec3& p : m.visible_corners[k]) {
        const double depth = -(view * glm::dvec4(p, 1.0)).z;
        lo = std::min(lo, depth);
        hi = std::max(hi, depth);
      }
      const double i0 = std::ceil((lo - first) / spacing - 1e-6);
      const double i1 = std::floor((hi - first) / spacing + 1e-6);
      begin[k] = static_cast<std::uint32_t>(std::clamp(i0, 0.0, static_cast<double>(planes)));
      end[k] = static_cast<std::uint32_t>(std::clamp(i1 + 1.0, 0.0, static_cast<double>(planes)));
      for (std::uint32_t i = begin[k]; i < end[k]; ++i) ++starts[i + 1];
    }
    for (std::uint32_t i = 0; i < planes; ++i) starts[i + 1] += starts[i];
    m.work.resize(starts[planes]);
    std::vector<std::uint32_t> fill(starts.begin(), starts.end() - 1);
    for (std::size_t k = 0; k < m.visible_corners.size(); ++k) {  // newest first already
      for (std::uint32_t i = begin[k]; i < end[k]; ++i) {
        m.work[fill[i]++] = {static_cast<std::uint32_t>(k), i};
      }
    }
    if (!m.work_list) m.work_list = create_buffer();
    glNamedBufferData(m.work_list.get(),
                      static_cast<GLsizeiptr>(std::max<std::size_t>(m.work.size(), 1) * 8),
                      m.work.empty() ? nullptr : m.work.data(), GL_STREAM_DRAW);
  }
  m.stats = {
      planes,         spacing,         static_cast<std::uint32_t>(m.drawn),      m.transparent,
      m.built_prisms, m.built_unsplit, static_cast<std::uint32_t>(m.work.size())};

  m.begin_accumulation(settings);

  if (planes > 0 && !m.work.empty()) {
    const glm::dmat4 projection = projection_matrix(camera, aspect, std::max(near_clip * 0.5, 1e-6),
                                                    std::max(far_depth * 1.5, near_clip + 1e-3));
    GLuint program = m.slice_program.get();
    glUseProgram(program);
    const glm::mat4 view_projection = to_float(projection * view);
    const glm::mat4 view_f = to_float(view);
    glUniformMatrix4fv(glGetUniformLocation(program, "u_view_projection"), 1, GL_FALSE,
                       glm::value_ptr(view_projection));
    glUniformMatrix4fv(glGetUniformLocation(program, "u_view"), 1, GL_FALSE,
                       glm::value_ptr(view_f));
    glUniform1f(glGetUniformLocation(program, "u_first_depth"),
                static_cast<float>(near_clip + 0.5 * spacing));
    glUniform1f(glGetUniformLocation(program, "u_spacing"), static_cast<float>(spacing));
    glUniform1i(glGetUniformLocation(program, "u_plane_count"), static_cast<GLint>(planes));
    glUniform1i(glGetUniformLocation(program, "u_layers"), static_cast<GLint>(m.store.capacity()));
    glUniform3f(glGetUniformLocation(program, "u_texture_size"),
                static_cast<float>(m.store_gl.width()), static_cast<float>(m.store_gl.height()),
                static_cast<float>(m.store_gl.layer_count()));
    glUniform1f(glGetUniformLocation(program, "u_spacing_ratio"),
                static_cast<float>(spacing / settings.transfer.reference_spacing_m()));
    glUniform1i(glGetUniformLocation(program, "u_perspective"), perspective ? 1 : 0);
    const double tan_half = std::tan(camera.vertical_fov_deg * 3.14159265358979323846 / 360.0);
    glUniform2f(glGetUniformLocation(program, "u_viewport"), static_cast<float>(settings.width),
                static_cast<float>(settings.height));
    glUniform2f(glGetUniformLocation(program, "u_tan_half_fov"),
                static_cast<float>(tan_half * aspect), static_cast<float>(tan_half));
    glUniform1i(glGetUniformLocation(program, "u_overwrite"),
                settings.compositing == Compositing::Overwrite ? 1 : 0);
    glUniform1i(glGetUniformLocation(program, "u_volume"), 0);
    glUniform1i(glGetUniformLocation(program, "u_transfer"), 1);
    m.store_gl.bind(0, kLayersBinding);
    glBindTextureUnit(1, m.transfer.get());
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, kHexahedraBinding, m.hexahedra.get());
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, kWorkListBinding, m.work_list.get());

    Impl::enable_under_blending();
    if (settings.compositing == Compositing::Overwrite) {
      glEnable(GL_DEPTH_TEST);
      glDepthFunc(GL_LESS);
      glDepthMask(GL_TRUE);
    } else {
      glDisable(GL_DEPTH_TEST);
    }
    glBindVertexArray(m.empty_vao.get());
    // One draw call for the frame, in compositing order.
    glDrawArrays(GL_POINTS, 0, static_cast<GLsizei>(m.work.size()));
    glDisable(GL_BLEND);
    glDisable(GL_DEPTH_TEST);
  }

  return m.composite_and_read(settings);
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
  m.store_gl.bind(0, kLayersBinding);
  Impl::enable_under_blending();
  glBindVertexArray(m.empty_vao.get());
  glDrawArraysInstanced(GL_TRIANGLE_STRIP, 0, 4, static_cast<GLsizei>(m.stats.planes));
  glDisable(GL_BLEND);
  return m.composite_and_read(settings);
}

io::RgbaImage VolumeRenderer::Impl::composite_and_read(const RenderSettings& settings) {
  Impl& m = *this;
  const auto w = static_cast<GLsizei>(settings.width);
  const auto h = static_cast<GLsizei>(settings.height);
  glBindFramebuffer(GL_FRAMEBUFFER, m.output_fbo.get());
  glUseProgram(m.composite_program.get());
  glUniform1i(glGetUniformLocation(m.composite_program.get(), "u_accumulated"), 0);
  glUniform3f(glGetUniformLocation(m.composite_program.get(), "u_background"),
              static_cast<float>(settings.background.r), static_cast<float>(settings.background.g),
              static_cast<float>(settings.background.b));
  glBindTextureUnit(0, m.accumulation.get());
  glBindVertexArray(m.empty_vao.get());
  glDrawArrays(GL_TRIANGLES, 0, 3);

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
  return image;
}

}  // namespace echoslice::render
