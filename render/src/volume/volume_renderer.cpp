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

#include "echoslice/io/core/assert.hpp"
#include "echoslice/reconstruction/hexahedron.hpp"
#include "echoslice/reconstruction/scan_pairing.hpp"
#include "echoslice/reconstruction/store_admission.hpp"
#include "echoslice/render/core/measures.hpp"
#include "gl/async_readback.hpp"
#include "gl/shader_program.hpp"
#include "volume/scan_store_gl.hpp"

namespace echoslice::render {

namespace {

using namespace detail;

constexpr GLuint kHexahedraBinding = 0;
constexpr GLuint kLayersBinding = 1;
constexpr GLuint kWorkListBinding = 2;
constexpr std::uint32_t kMaxPlanes = 8192;
constexpr int kMaxKernelTaps = 32;  // occlusion_blur.frag's u_taps
constexpr std::uint32_t kMaxPlanesPerStep = 16;
constexpr int kKernelTapsPerAxis = 21;
constexpr int kSpreadTapsPerAxis = 5;
constexpr double kStepTexels = 2.0;
constexpr std::uint32_t kMaxBands = 16;  // kernels wider than the 9-point stencil

// std430 image of the shaders' `Hexahedron` (common.glsl).
struct HexahedronRecord {
  std::array<std::array<float, 4>, 8> corner;
  std::array<std::array<float, 4>, 4> plane;
  std::array<std::int32_t, 4> info;
  std::array<float, 4> tile;
  std::array<float, 4> ages;
};
static_assert(sizeof(HexahedronRecord) == 15 * 16);

bool alike(const reconstruction::StoredScan& a, const reconstruction::StoredScan& b) {
  return a.width == b.width && a.height == b.height && a.geometry == b.geometry &&
         a.valid == b.valid;
}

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
    std::vector<std::string> defines;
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
  // What the drawn hexahedra need of the slice shaders: two-face sampling for pairs of
  // different faces (their count is a frame statistic), and which pixel mappings occur.
  std::uint32_t drawn_mixed_faces = 0;
  bool drawn_fan_faces = false;
  bool drawn_cartesian_faces = false;
  std::uint32_t transparent = 0;
  bool cull_valid = false;
  bool culled = false;
  std::optional<double> culled_threshold;

  // Eye-space corners of the visible hexahedra are not kept; their world corners are, to
  // bucket them by plane each frame.
  std::vector<std::array<glm::dvec3, 8>> visible_corners;
  GLBuffer work_list;
  std::vector<std::array<std::uint32_t, 2>> work;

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

  // Shading (docs/rendering.md, "Shading"), created on the first shaded frame: the slice
  // variant with SHADOWS, the occlusion passes, a frame-sized opacity target beside the
  // colour, and two occlusion-resolution buffers used in turn for O and B.
  GLProgram blur_program;          // zero-mean elliptical taps, bilinear
  GLProgram stencil_blur_program;  // the 9-point covariance stencil
  GLProgram accumulate_program;
  GLTexture shadow_table;
  std::vector<ShadowPoint> shadow_table_points;  // of the uploaded table; empty: none yet
  ColourSpace shadow_table_space = ColourSpace::Rgb;
  GLTexture step_alpha;
  GLFramebuffer shaded_fbo;
  std::uint32_t shaded_width = 0;
  std::uint32_t shaded_height = 0;
  std::array<GLTexture, 2> occlusion;
  std::array<GLFramebuffer, 2> occlusion_fbo;
  std::uint32_t occlusion_width = 0;  // allocated
  std::uint32_t occlusion_height = 0;
  // G_ε, rebuilt only when the light or the step's slab distance changes.
  std::optional<OcclusionKernel> kernel;
  Light kernel_light;
  // Work-list offset of each drawing step (plane in drawing order), planes + 1 entries.
  std::vector<std::uint32_t> step_starts;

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
  // With outlines, hexahedra reaching the outline threshold are drawn even where clear.
  void upload_visible(const TransferFunction& transfer_function, bool cull,
                      std::optional<double> outline_threshold) {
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
    if (cull_valid && !table_changed && cull == culled && outline_threshold == culled_threshold) {
      return;
    }
    culled = cull;
    culled_threshold = outline_threshold;
    const double newest_time = store.empty() ? 0.0 : store.newest().timestamp_s;
    // Newest first, so that within a plane newer polygons are drawn first (front).
    std::vector<HexahedronRecord> records;
    records.reserve(built.size());
    visible_corners.clear();
    transparent = 0;
    drawn_mixed_faces = 0;
    drawn_fan_faces = false;
    drawn_cartesian_faces = false;
    for (auto it = built.rbegin(); it != built.rend(); ++it) {
      const reconstruction::Hexahedron& h = *it;
      if (cull && transfer_function.transparent_over(h.min_intensity, h.max_intensity) &&
          !(outline_threshold && h.max_intensity >= *outline_threshold)) {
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
      if (!same) ++drawn_mixed_faces;
      for (std::uint32_t layer : {h.pair.older_layer, h.pair.newer_layer}) {
        const bool fan = std::holds_alternative<io::FanGeometry>(store.layer(layer).geometry);
        drawn_fan_faces = drawn_fan_faces || fan;
        drawn_cartesian_faces = drawn_cartesian_faces || !fan;
      }
      // Open at the valid extent's far edges, which the valid test already closes.
      const io::PixelRect& valid = store.layer(h.pair.older_layer).valid;
      const io::PixelRect& t = h.older_tile;
      const bool last_u = t.x + t.width >= valid.x + valid.width;
      const bool last_v = t.y + t.height >= valid.y + valid.height;
      record.tile = {static_cast<float>(t.x), static_cast<float>(t.y),
                     last_u ? 1e30f : static_cast<float>(t.x + t.width),
                     last_v ? 1e30f : static_cast<float>(t.y + t.height)};
      record.ages = {static_cast<float>(newest_time - store.layer(h.pair.older_layer).timestamp_s),
                     static_cast<float>(newest_time - store.layer(h.pair.newer_layer).timestamp_s),
                     0.0f, 0.0f};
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

  // The variant the drawn hexahedra need, with or without shadows and outlines.
  SliceVariant slice_variant(bool shadows, bool outlines) const {
    return {shadows, outlines, drawn_mixed_faces > 0, drawn_fan_faces, drawn_cartesian_faces};
  }

  GLuint slice_program_for(const SliceVariant& variant) {
    GLProgram& program = slice_programs[variant.index()];
    if (!program) {
      program = build_program({{GL_VERTEX_SHADER, "slice.vert"},
                               {GL_GEOMETRY_SHADER, "slice.geom"},
                               {GL_FRAGMENT_SHADER, "slice.frag"}},
                              variant.defines());
    }
    return program.get();
  }

  // Temporal outlines: the membership/stamp target beside the colour (attachment 2 of both
  // slice framebuffers) and the image-space passes' targets, all frame-sized.
  struct OutlineTarget {
    GLTexture texture;
    GLFramebuffer fbo;
  };
  OutlineTarget membership, nearest_in_row, dilated, blurred_rows, blurred;
  GLProgram dilate_rows_program, dilate_columns_program, blur_rows_program, blur_columns_program;
  GLProgram outline_composite_program;
  GLTexture band_table;
  std::uint32_t outline_width = 0;
  std::uint32_t outline_height = 0;
  // The frame's rectangle where the bounds project (x0, y0, x1, y1), set by render().
  std::array<GLint, 4> frame_rect{0, 0, 0, 0};
  // The outline passes' rectangle this frame: the above, grown by the band's radius.
  std::array<GLint, 4> outline_rect{0, 0, 0, 0};

  void ensure_outlines(std::uint32_t width, std::uint32_t height) {
    if (!dilate_rows_program) {
      auto image_pass = [](const char* file, std::vector<std::string> defines) {
        return build_program({{GL_VERTEX_SHADER, "fullscreen.vert"}, {GL_FRAGMENT_SHADER, file}},
                             defines);
      };
      dilate_rows_program = image_pass("outline_dilate.frag", {"ROWS"});
      dilate_columns_program = image_pass("outline_dilate.frag", {});
      blur_rows_program = image_pass("outline_blur.frag", {"HORIZONTAL"});
      blur_columns_program = image_pass("outline_blur.frag", {});
      outline_composite_program = image_pass("composite.frag", {"OUTLINES"});
      band_table = create_texture(GL_TEXTURE_1D);
      glTextureStorage1D(band_table.get(), 1, GL_RGBA32F, kMaxBands);
      glTextureParameteri(band_table.get(), GL_TEXTURE_MIN_FILTER, GL_NEAREST);
      glTextureParameteri(band_table.get(), GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    }
    if (outline_width == width && outline_height == height && membership.texture) return;
    auto target = [&](OutlineTarget& t, GLenum format) {
      t.texture = create_texture(GL_TEXTURE_2D);
      glTextureStorage2D(t.texture.get(), 1, format, static_cast<GLsizei>(width),
                         static_cast<GLsizei>(height));
      t.fbo = create_framebuffer();
      glNamedFramebufferTexture(t.fbo.get(), GL_COLOR_ATTACHMENT0, t.texture.get(), 0);
    };
    target(membership, GL_RG32F);
    target(nearest_in_row, GL_RG32F);
    target(dilated, GL_RG32F);
    target(blurred_rows, GL_R32F);
    target(blurred, GL_R32F);
    outline_width = width;
    outline_height = height;
  }

  // Which targets the slices write: colour always, the step's opacity when shaded,
  // membership when outlined.
  void select_slice_targets(GLuint fbo, bool shaded, bool outlined) {
    if (outlined) glNamedFramebufferTexture(fbo, GL_COLOR_ATTACHMENT2, membership.texture.get(), 0);
    const GLenum buffers[3] = {GL_COLOR_ATTACHMENT0,
                               shaded ? GLenum{GL_COLOR_ATTACHMENT1} : GLenum{GL_NONE},
                               outlined ? GLenum{GL_COLOR_ATTACHMENT2} : GLenum{GL_NONE}};
    glNamedFramebufferDrawBuffers(fbo, outlined ? 3 : (shaded ? 2 : 1), buffers);
  }

  void run_outline_passes(const RenderSettings& settings);

  void ensure_shading(std::uint32_t width, std::uint32_t height) {
    if (!blur_program) {
      blur_program = build_program(
          {{GL_VERTEX_SHADER, "fullscreen.vert"}, {GL_FRAGMENT_SHADER, "occlusion_blur.frag"}});
      stencil_blur_program = build_program(
          {{GL_VERTEX_SHADER, "fullscreen.vert"}, {GL_FRAGMENT_SHADER, "occlusion_blur.frag"}},
          {"STENCIL"});
      accumulate_program = build_program({{GL_VERTEX_SHADER, "fullscreen.vert"},
                                          {GL_FRAGMENT_SHADER, "occlusion_accumulate.frag"}});
      shadow_table = create_texture(GL_TEXTURE_1D);
      glTextureStorage1D(shadow_table.get(), 1, GL_RGBA32F, kShadowTableSize);
      glTextureParameteri(shadow_table.get(), GL_TEXTURE_MIN_FILTER, GL_LINEAR);
      glTextureParameteri(shadow_table.get(), GL_TEXTURE_MAG_FILTER, GL_LINEAR);
      glTextureParameteri(shadow_table.get(), GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    }
    if (shaded_width != width || shaded_height != height || !shaded_fbo) {
      step_alpha = create_texture(GL_TEXTURE_2D);
      glTextureStorage2D(step_alpha.get(), 1, GL_R32F, static_cast<GLsizei>(width),
                         static_cast<GLsizei>(height));
      set_linear_zero_border(step_alpha.get());
      shaded_fbo = create_framebuffer();
      glNamedFramebufferTexture(shaded_fbo.get(), GL_COLOR_ATTACHMENT0, accumulation.get(), 0);
      glNamedFramebufferTexture(shaded_fbo.get(), GL_COLOR_ATTACHMENT1, step_alpha.get(), 0);
      glNamedFramebufferTexture(shaded_fbo.get(), GL_DEPTH_ATTACHMENT, depth.get(), 0);
      const GLenum buffers[2] = {GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1};
      glNamedFramebufferDrawBuffers(shaded_fbo.get(), 2, buffers);
      ECHOSLICE_ASSERT(glCheckNamedFramebufferStatus(shaded_fbo.get(), GL_FRAMEBUFFER) ==
                           GL_FRAMEBUFFER_COMPLETE,
                       "shaded framebuffer incomplete");
      shaded_width = width;
      shaded_height = height;
    }
  }

  static void set_linear_zero_border(GLuint texture) {
    const float zero[4] = {0.0f, 0.0f, 0.0f, 0.0f};
    glTextureParameteri(texture, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    glTextureParameteri(texture, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glTextureParameteri(texture, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_BORDER);
    glTextureParameteri(texture, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_BORDER);
    glTextureParameterfv(texture, GL_TEXTURE_BORDER_COLOR, zero);
  }

  // The occlusion grid, allocated in steps of 64 texels so that a moving camera (whose grid
  // changes size slightly every frame) does not reallocate every frame.
  void ensure_occlusion_grid(std::uint32_t width, std::uint32_t height) {
    if (width <= occlusion_width && height <= occlusion_height && occlusion[0]) return;
    occlusion_width = std::max(occlusion_width, (width + 63) / 64 * 64);
    occlusion_height = std::max(occlusion_height, (height + 63) / 64 * 64);
    for (int i = 0; i < 2; ++i) {
      occlusion[i] = create_texture(GL_TEXTURE_2D);
      glTextureStorage2D(occlusion[i].get(), 1, GL_R32F, static_cast<GLsizei>(occlusion_width),
                         static_cast<GLsizei>(occlusion_height));
      set_linear_zero_border(occlusion[i].get());  // beyond the grid nothing occludes
      occlusion_fbo[i] = create_framebuffer();
      glNamedFramebufferTexture(occlusion_fbo[i].get(), GL_COLOR_ATTACHMENT0, occlusion[i].get(),
                                0);
      ECHOSLICE_ASSERT(glCheckNamedFramebufferStatus(occlusion_fbo[i].get(), GL_FRAMEBUFFER) ==
                           GL_FRAMEBUFFER_COMPLETE,
                       "occlusion framebuffer incomplete");
    }
  }

  // Tabulated (256 colour conversions) and uploaded only when the function changes.
  void upload_shadow_table(const ShadowTransferFunction& function) {
    const bool same = shadow_table_space == function.colour_space() &&
                      std::equal(shadow_table_points.begin(), shadow_table_points.end(),
                                 function.points().begin(), function.points().end(),
                                 [](const ShadowPoint& a, const ShadowPoint& b) {
                                   return a.shadowiness == b.shadowiness && a.colour == b.colour &&
                                          a.blend == b.blend;
                                 });
    if (same && !shadow_table_points.empty()) return;
    const std::vector<float> values = function.tabulate(kShadowTableSize);
    glTextureSubImage1D(shadow_table.get(), 0, 0, kShadowTableSize, GL_RGBA, GL_FLOAT,
                        values.data());
    shadow_table_points = function.points();
    shadow_table_space = function.colour_space();
  }

  const OcclusionKernel& kernel_for(const Light& light, double distance) {
    const bool same =
        kernel && kernel->distance == distance && kernel_light.tilt_deg == light.tilt_deg &&
        kernel_light.azimuth_deg == light.azimuth_deg &&
        kernel_light.aperture_deg == light.aperture_deg && kernel_light.falloff == light.falloff;
    if (!same) {
      // Fine enough that its moments are those of the continuous kernel.
      kernel = build_occlusion_kernel(light, distance, kKernelTapsPerAxis);
      kernel_light = light;
    }
    return *kernel;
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
  impl_->rebuild_hexahedra(impl_->built_skip == 0 ? 1 : impl_->built_skip, impl_->built_tolerance);
  return impl_->bounds;
}

io::RgbaImage VolumeRenderer::render(const RenderSettings& settings) {
  ECHOSLICE_ASSERT(settings.width > 0 && settings.height > 0, "a frame has pixels");
  ECHOSLICE_ASSERT(settings.skip >= 1, "scan skipping k is at least 1");
  Impl& m = *impl_;
  m.rebuild_hexahedra(settings.skip, settings.skip_tolerance_m);
  const bool outlined = settings.outlines.enabled;
  m.upload_visible(settings.transfer, settings.compositing == Compositing::AlphaBlend,
                   outlined ? std::optional<double>(settings.outlines.threshold) : std::nullopt);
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
  const bool shaded = settings.light.enabled && planes > 0;
  if (shaded) {
    const io::Status light_ok = validate_light(settings.light);
    ECHOSLICE_ASSERT(light_ok.ok(), "the light is validated with the configuration");
    ECHOSLICE_ASSERT(settings.shadows.buffer_divisor >= 1 && settings.shadows.buffer_divisor <= 16,
                     "the occlusion buffer divisor lies in [1, 16]");
  }
  // A light behind the volume: planes are drawn far to near, composited with `over`.
  const bool back_to_front = shaded && light_behind(settings.light);
  const bool blend_within_plane = settings.compositing == Compositing::AlphaBlend;
  // The (hexahedron, plane) pairs whose depth ranges overlap, in drawing order: plane by
  // plane, and within a plane newest first (under) or, drawing far to near with `over`,
  // oldest first — so newer polygons end in front either way. The geometry shader then runs
  // only where a polygon may come out (llvmpipe runs it on one thread).
  m.work.clear();
  m.step_starts.assign(planes + 1, 0);
  if (planes > 0) {
    const double first = near_clip + 0.5 * spacing;
    auto step_of = [&](std::uint32_t plane) { return back_to_front ? planes - 1 - plane : plane; };
    std::vector<std::uint32_t> begin(m.visible_corners.size()), end(m.visible_corners.size());
    std::vector<std::uint32_t>& starts = m.step_starts;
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
      for (std::uint32_t i = begin[k]; i < end[k]; ++i) ++starts[step_of(i) + 1];
    }
    for (std::uint32_t i = 0; i < planes; ++i) starts[i + 1] += starts[i];
    m.work.resize(starts[planes]);
    std::vector<std::uint32_t> fill(starts.begin(), starts.end() - 1);
    const std::size_t count = m.visible_corners.size();
    const bool oldest_first = back_to_front && blend_within_plane;
    for (std::size_t n = 0; n < count; ++n) {  // visible_corners is newest first
      const std::size_t k = oldest_first ? count - 1 - n : n;
      for (std::uint32_t i = begin[k]; i < end[k]; ++i) {
        m.work[fill[step_of(i)]++] = {static_cast<std::uint32_t>(k), i};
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
  m.stats.mixed_face_hexahedra = m.drawn_mixed_faces;

  const glm::dmat4 projection = projection_matrix(camera, aspect, std::max(near_clip * 0.5, 1e-6),
                                                  std::max(far_depth * 1.5, near_clip + 1e-3));
  m.world_to_clip = projection * view * glm::translate(glm::dmat4(1.0), -m.origin);
  m.begin_accumulation(settings);
  if (outlined) {
    ECHOSLICE_ASSERT(settings.outlines.bands >= 1 && settings.outlines.bands <= kMaxBands &&
                         settings.outlines.band_duration_s > 0.0 &&
                         settings.outlines.scale_px >= 0.0 && settings.outlines.scale_px <= 64.0,
                     "outline settings are validated with the configuration");
    m.ensure_outlines(settings.width, settings.height);
    m.select_slice_targets(m.accumulation_fbo.get(), false, true);
    const float none[4] = {0.0f, -1.0f, 0.0f, 0.0f};
    glClearNamedFramebufferfv(m.accumulation_fbo.get(), GL_COLOR, 2, none);
  } else {
    m.select_slice_targets(m.accumulation_fbo.get(), false, false);
  }
  m.outline_rect = {0, 0, 0, 0};  // nothing outlined unless the passes run
  if (planes == 0 || m.work.empty()) return m.composite_and_read(settings);

  const double tan_half = std::tan(camera.vertical_fov_deg * 3.14159265358979323846 / 360.0);
  // Where the bounds project (GL window coordinates, a pixel of margin): the passes that
  // follow the slices need not look elsewhere.
  m.frame_rect = {0, 0, static_cast<GLint>(settings.width), static_cast<GLint>(settings.height)};
  {
    double lo_x = 1e300, lo_y = 1e300, hi_x = -1e300, hi_y = -1e300;
    bool in_front = true;
    for (int corner = 0; corner < 8; ++corner) {
      const glm::dvec3 p((corner & 1) ? m.bounds.max.x : m.bounds.min.x,
                         (corner & 2) ? m.bounds.max.y : m.bounds.min.y,
                         (corner & 4) ? m.bounds.max.z : m.bounds.min.z);
      const glm::dvec4 clip = projection * view * glm::dvec4(p - m.origin, 1.0);
      if (!(clip.w > 1e-9)) in_front = false;
      const double px = (clip.x / clip.w + 1.0) * 0.5 * settings.width;
      const double py = (clip.y / clip.w + 1.0) * 0.5 * settings.height;
      lo_x = std::min(lo_x, px);
      hi_x = std::max(hi_x, px);
      lo_y = std::min(lo_y, py);
      hi_y = std::max(hi_y, py);
    }
    if (in_front) {
      auto& r = m.frame_rect;
      r[0] = std::clamp(static_cast<GLint>(std::floor(lo_x)) - 1, 0, r[2]);
      r[1] = std::clamp(static_cast<GLint>(std::floor(lo_y)) - 1, 0, r[3]);
      r[2] = std::clamp(static_cast<GLint>(std::ceil(hi_x)) + 1, r[0], r[2]);
      r[3] = std::clamp(static_cast<GLint>(std::ceil(hi_y)) + 1, r[1], r[3]);
    }
  }
  auto set_slice_uniforms = [&](GLuint program) {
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
    glUniform1i(glGetUniformLocation(program, "u_back_to_front"), back_to_front ? 1 : 0);
    glUniform1i(glGetUniformLocation(program, "u_layers"), static_cast<GLint>(m.store.capacity()));
    glUniform3f(glGetUniformLocation(program, "u_texture_size"),
                static_cast<float>(m.store_gl.width()), static_cast<float>(m.store_gl.height()),
                static_cast<float>(m.store_gl.layer_count()));
    glUniform1f(glGetUniformLocation(program, "u_spacing_ratio"),
                static_cast<float>(spacing / settings.transfer.reference_spacing_m()));
    glUniform1i(glGetUniformLocation(program, "u_perspective"), perspective ? 1 : 0);
    glUniform2f(glGetUniformLocation(program, "u_viewport"), static_cast<float>(settings.width),
                static_cast<float>(settings.height));
    glUniform2f(glGetUniformLocation(program, "u_tan_half_fov"),
                static_cast<float>(tan_half * aspect), static_cast<float>(tan_half));
    glUniform1i(glGetUniformLocation(program, "u_overwrite"),
                settings.compositing == Compositing::Overwrite ? 1 : 0);
    glUniform1i(glGetUniformLocation(program, "u_volume"), 0);
    glUniform1i(glGetUniformLocation(program, "u_transfer"), 1);
    if (outlined) {
      glUniform1f(glGetUniformLocation(program, "u_threshold"),
                  static_cast<float>(settings.outlines.threshold));
      glUniform1f(glGetUniformLocation(program, "u_outline_window"),
                  static_cast<float>(settings.outlines.bands * settings.outlines.band_duration_s));
    }
  };
  auto set_slice_state = [&]() {
    m.store_gl.bind(0, kLayersBinding);
    glBindTextureUnit(1, m.transfer.get());
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, kHexahedraBinding, m.hexahedra.get());
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, kWorkListBinding, m.work_list.get());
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
    set_slice_uniforms(m.slice_program_for(m.slice_variant(false, outlined)));
    set_slice_state();
    // One draw call for the frame, in compositing order.
    glDrawArrays(GL_POINTS, 0, static_cast<GLsizei>(m.work.size()));
    glDisable(GL_BLEND);
    glDisable(GL_DEPTH_TEST);
    if (outlined) m.run_outline_passes(settings);
    return m.composite_and_read(settings);
  }

  // Multidirectional occlusion shading (docs/rendering.md, "Shading"): steps of `per_step`
  // planes; before each, the occlusion O of the previous step is blurred by the steps'
  // G_ε into B; the step's planes are shaded by λ = 1 / (1 + B) and their opacity summed;
  // then O = B + that opacity. O lives on a grid that drifts with the light.
  const std::uint32_t divisor = settings.shadows.buffer_divisor;
  m.ensure_shading(settings.width, settings.height);
  m.upload_shadow_table(settings.shadows.transfer);
  const Light& light = settings.light;
  const double focal_px =
      perspective ? settings.height / (2.0 * tan_half) : settings.height / *camera.ortho_height_m;
  auto pixels_per_metre = [&](double z) { return perspective ? focal_px / z : focal_px; };
  const double first = near_clip + 0.5 * spacing;
  const double sign = back_to_front ? -1.0 : 1.0;
  auto plane_depth = [&](double drawn) {
    return first + (back_to_front ? planes - 1 - drawn : drawn) * spacing;
  };
  const double reference_s = sign * plane_depth(0);
  // G_ε for one plane spacing, as its moments: the mean drifts the grid, the covariance is
  // each step's blur (m planes: m times the covariance).
  const KernelMoments moments = kernel_moments(m.kernel_for(light, spacing));
  const glm::dvec2 drift = moments.mean / spacing;  // metres sideways per metre of traversal
  // Grid texels of `divisor` frame pixels at the middle depth.
  double texel = divisor / pixels_per_metre(near_clip + 0.5 * span);
  // The grid covers every light ray through the bounds (an affine map of their corners).
  glm::dvec2 lo(1e300), hi(-1e300);
  for (int corner = 0; corner < 8; ++corner) {
    const glm::dvec3 p((corner & 1) ? m.bounds.max.x : m.bounds.min.x,
                       (corner & 2) ? m.bounds.max.y : m.bounds.min.y,
                       (corner & 4) ? m.bounds.max.z : m.bounds.min.z);
    const glm::dvec4 eye = view * glm::dvec4(p - m.origin, 1.0);
    const double z = std::max(-eye.z, near_clip);
    // Perspective: the lateral position where the corner's view ray crosses depth z.
    const glm::dvec2 lateral = glm::dvec2(eye.x, eye.y) * (perspective ? z / -eye.z : 1.0);
    const glm::dvec2 ray = lateral + (sign * z - reference_s) * drift;
    lo = glm::min(lo, ray);
    hi = glm::max(hi, ray);
  }
  constexpr double kMaxGrid = 2048.0;
  texel = std::max({texel, (hi.x - lo.x) / (kMaxGrid - 4.0), (hi.y - lo.y) / (kMaxGrid - 4.0)});
  const glm::dvec2 grid_origin = lo - 2.0 * texel;
  const auto gw = static_cast<GLsizei>(std::ceil((hi.x - lo.x) / texel) + 4.0);
  const auto gh = static_cast<GLsizei>(std::ceil((hi.y - lo.y) / texel) + 4.0);
  m.ensure_occlusion_grid(static_cast<std::uint32_t>(gw), static_cast<std::uint32_t>(gh));
  const glm::dmat2 plane_covariance = moments.covariance / (texel * texel);  // texels²
  std::uint32_t per_step = settings.shadows.planes_per_step.value_or(0);
  if (per_step == 0) {
    // Steps no deeper than kStepTexels grid texels are wide (the occlusion is resolved about
    // alike across and along the view), and no more planes than the 9-point stencil blurs
    // exactly (docs/performance.md measures the choice).
    const double trace = plane_covariance[0][0] + plane_covariance[1][1];
    per_step = static_cast<std::uint32_t>(std::clamp(
        std::floor(std::min(0.9 / std::max(trace, 1e-12), kStepTexels * texel / spacing)), 1.0,
        static_cast<double>(kMaxPlanesPerStep)));
  }
  const std::uint32_t steps = (planes + per_step - 1) / per_step;
  m.stats.shadow_steps = steps;
  m.stats.planes_per_step = per_step;
  m.stats.shadow_grid_width = static_cast<std::uint32_t>(gw);
  m.stats.shadow_grid_height = static_cast<std::uint32_t>(gh);
  // The blur of a step of per_step planes: the stencil of per_step × the plane's covariance,
  // or, where that is wider than the stencil reaches, the kernel of a distance as much
  // wider (√per_step spacings: the same covariance) without its mean.
  const auto stencil = covariance_stencil(plane_covariance * static_cast<double>(per_step));
  std::array<float, 9> stencil_weights{};
  std::array<float, 4 * kMaxKernelTaps> taps{};
  GLint tap_count = 0;
  if (stencil) {
    for (std::size_t k = 0; k < 9; ++k) stencil_weights[k] = static_cast<float>((*stencil)[k]);
  } else {
    const OcclusionKernel wide = build_occlusion_kernel(
        light, spacing * std::sqrt(static_cast<double>(per_step)), kSpreadTapsPerAxis);
    const glm::dvec2 mean = kernel_moments(wide).mean;
    for (const KernelTap& tap : wide.taps) {
      const glm::dvec2 offset = (tap.offset - mean) / texel;
      taps[4 * tap_count + 0] = static_cast<float>(offset.x);
      taps[4 * tap_count + 1] = static_cast<float>(offset.y);
      taps[4 * tap_count + 2] = static_cast<float>(tap.weight);
      ++tap_count;
    }
  }

  const auto aw = static_cast<float>(m.occlusion_width);
  const auto ah = static_cast<float>(m.occlusion_height);
  const float zero[4] = {0.0f, 0.0f, 0.0f, 0.0f};
  for (int i = 0; i < 2; ++i)
    glClearNamedFramebufferfv(m.occlusion_fbo[i].get(), GL_COLOR, 0, zero);
  m.select_slice_targets(m.shaded_fbo.get(), true, outlined);
  glClearNamedFramebufferfv(m.shaded_fbo.get(), GL_COLOR, 1, zero);
  // Polygons cover only where the bounds project: each step clears its opacity there only.
  const auto [x0, y0, x1, y1] = m.frame_rect;

  const glm::vec2 frame_centre(0.5f * static_cast<float>(settings.width),
                               0.5f * static_cast<float>(settings.height));
  GLuint blur = stencil ? m.stencil_blur_program.get() : m.blur_program.get();
  glUseProgram(blur);
  glUniform1i(glGetUniformLocation(blur, "u_occlusion"), 0);
  glUniform2i(glGetUniformLocation(blur, "u_grid"), gw, gh);
  if (stencil) {
    glUniform1fv(glGetUniformLocation(blur, "u_stencil"), 9, stencil_weights.data());
  } else {
    glUniform2f(glGetUniformLocation(blur, "u_size"), aw, ah);
    glUniform1i(glGetUniformLocation(blur, "u_tap_count"), tap_count);
    glUniform4fv(glGetUniformLocation(blur, "u_taps"), kMaxKernelTaps, taps.data());
  }
  GLuint accumulate = m.accumulate_program.get();
  glUseProgram(accumulate);
  glUniform1i(glGetUniformLocation(accumulate, "u_blurred"), 0);
  glUniform1i(glGetUniformLocation(accumulate, "u_alpha"), 1);
  glUniform2f(glGetUniformLocation(accumulate, "u_frame_size"), static_cast<float>(settings.width),
              static_cast<float>(settings.height));
  glUniform2f(glGetUniformLocation(accumulate, "u_frame_centre"), frame_centre.x, frame_centre.y);
  glUniform2f(glGetUniformLocation(accumulate, "u_grid_origin"), static_cast<float>(grid_origin.x),
              static_cast<float>(grid_origin.y));
  glUniform1f(glGetUniformLocation(accumulate, "u_grid_texel"), static_cast<float>(texel));
  GLuint slice = m.slice_program_for(m.slice_variant(true, outlined));
  set_slice_uniforms(slice);
  glUniform1i(glGetUniformLocation(slice, "u_occlusion"), 2);
  glUniform1i(glGetUniformLocation(slice, "u_shadow_transfer"), 3);
  glUniform2f(glGetUniformLocation(slice, "u_frame_centre"), frame_centre.x, frame_centre.y);
  glUniform1f(glGetUniformLocation(slice, "u_focal_px"), static_cast<float>(focal_px));
  glUniform2f(glGetUniformLocation(slice, "u_drift"), static_cast<float>(drift.x),
              static_cast<float>(drift.y));
  glUniform1f(glGetUniformLocation(slice, "u_traversal_sign"), static_cast<float>(sign));
  glUniform1f(glGetUniformLocation(slice, "u_reference_s"), static_cast<float>(reference_s));
  glUniform2f(glGetUniformLocation(slice, "u_grid_origin"), static_cast<float>(grid_origin.x),
              static_cast<float>(grid_origin.y));
  glUniform1f(glGetUniformLocation(slice, "u_grid_texel"), static_cast<float>(texel));
  glUniform2f(glGetUniformLocation(slice, "u_grid_size"), aw, ah);

  int current = 0;        // occlusion[current] holds O of the last step
  bool occluded = false;  // whether any step has added opacity to O yet
  for (std::uint32_t step = 0; step < steps; ++step) {
    const std::uint32_t t0 = step * per_step;
    const std::uint32_t t1 = std::min(t0 + per_step, planes);
    const GLint first_item = static_cast<GLint>(m.step_starts[t0]);
    const auto items = static_cast<GLsizei>(m.step_starts[t1] - m.step_starts[t0]);
    const int blurred = 1 - current;
    if (occluded) {  // B = G_ε * O, else B stays 0
      // The previous step had per_step planes (only the last step may have fewer).
      glDisable(GL_BLEND);
      glDisable(GL_DEPTH_TEST);
      glDisable(GL_SCISSOR_TEST);
      glBindFramebuffer(GL_FRAMEBUFFER, m.occlusion_fbo[blurred].get());
      glViewport(0, 0, gw, gh);
      glUseProgram(blur);
      glBindTextureUnit(0, m.occlusion[current].get());
      glBindVertexArray(m.empty_vao.get());
      glDrawArrays(GL_TRIANGLES, 0, 3);
    }
    if (items == 0) {  // O = B
      if (occluded) current = blurred;
      continue;
    }
    glBindFramebuffer(GL_FRAMEBUFFER, m.shaded_fbo.get());
    glViewport(0, 0, static_cast<GLsizei>(settings.width), static_cast<GLsizei>(settings.height));
    glEnable(GL_SCISSOR_TEST);
    glScissor(x0, y0, x1 - x0, y1 - y0);
    glClearBufferfv(GL_COLOR, 1, zero);
    glUseProgram(slice);
    set_slice_state();
    glEnablei(GL_BLEND, 1);
    glBlendEquationi(1, GL_FUNC_ADD);
    glBlendFunci(1, GL_ONE, GL_ONE);
    glBindTextureUnit(2, m.occlusion[blurred].get());
    glBindTextureUnit(3, m.shadow_table.get());
    glDrawArrays(GL_POINTS, first_item, items);

    glDisable(GL_BLEND);
    glDisable(GL_DEPTH_TEST);
    glDisable(GL_SCISSOR_TEST);
    glBindFramebuffer(GL_FRAMEBUFFER, m.occlusion_fbo[current].get());
    glViewport(0, 0, gw, gh);
    glUseProgram(accumulate);
    const double middle = plane_depth(0.5 * (t0 + t1 - 1));
    glUniform1f(glGetUniformLocation(accumulate, "u_pixels_per_metre"),
                static_cast<float>(pixels_per_metre(middle)));
    const glm::dvec2 step_drift = (sign * middle - reference_s) * drift;
    glUniform2f(glGetUniformLocation(accumulate, "u_step_drift"), static_cast<float>(step_drift.x),
                static_cast<float>(step_drift.y));
    glBindTextureUnit(0, m.occlusion[blurred].get());
    glBindTextureUnit(1, m.step_alpha.get());
    glBindVertexArray(m.empty_vao.get());
    glDrawArrays(GL_TRIANGLES, 0, 3);
    occluded = true;
  }
  glDisable(GL_SCISSOR_TEST);
  glViewport(0, 0, static_cast<GLsizei>(settings.width), static_cast<GLsizei>(settings.height));
  if (outlined) m.run_outline_passes(settings);
  return m.composite_and_read(settings);
}

void VolumeRenderer::Impl::run_outline_passes(const RenderSettings& settings) {
  Impl& m = *this;
  const OutlineSettings& o = settings.outlines;
  const auto radius = static_cast<GLint>(std::ceil(o.scale_px));
  const GLint frame[2] = {static_cast<GLint>(settings.width), static_cast<GLint>(settings.height)};
  glDisable(GL_BLEND);
  glDisable(GL_DEPTH_TEST);
  // Only around the bounds' projection, the band's radius beyond it; the composite ignores
  // the (stale) rest.
  auto& r = m.outline_rect;
  r = {std::max(m.frame_rect[0] - radius, 0), std::max(m.frame_rect[1] - radius, 0),
       std::min(m.frame_rect[2] + radius, frame[0]), std::min(m.frame_rect[3] + radius, frame[1])};
  glEnable(GL_SCISSOR_TEST);
  glScissor(r[0], r[1], r[2] - r[0], r[3] - r[1]);
  glViewport(0, 0, frame[0], frame[1]);
  glBindVertexArray(m.empty_vao.get());
  auto pass = [&](GLuint program, OutlineTarget& target, GLuint input, GLuint second) {
    glBindFramebuffer(GL_FRAMEBUFFER, target.fbo.get());
    glUseProgram(program);
    glUniform1i(glGetUniformLocation(program, "u_radius"), radius);
    glUniform2i(glGetUniformLocation(program, "u_frame"), frame[0], frame[1]);
    glUniform1f(glGetUniformLocation(program, "u_scale"), static_cast<float>(o.scale_px));
    glUniform1i(glGetUniformLocation(program, "u_input"), 0);
    glUniform1i(glGetUniformLocation(program, "u_membership"), 0);
    glUniform1i(glGetUniformLocation(program, "u_dilated"), 1);
    glBindTextureUnit(0, input);
    glBindTextureUnit(1, second);
    glDrawArrays(GL_TRIANGLES, 0, 3);
  };
  // Dilate the stamps into a band of the largest radius, then blur the membership.
  pass(m.dilate_rows_program.get(), m.nearest_in_row, m.membership.texture.get(), 0);
  pass(m.dilate_columns_program.get(), m.dilated, m.nearest_in_row.texture.get(), 0);
  pass(m.blur_rows_program.get(), m.blurred_rows, m.membership.texture.get(),
       m.dilated.texture.get());
  pass(m.blur_columns_program.get(), m.blurred, m.blurred_rows.texture.get(),
       m.dilated.texture.get());
  std::vector<glm::dvec3> colours =
      o.band_colours.empty() ? default_band_colours(o.bands) : o.band_colours;
  std::vector<float> bands(4 * kMaxBands, 0.0f);
  for (std::size_t i = 0; i < colours.size() && i < kMaxBands; ++i) {
    for (int c = 0; c < 3; ++c) bands[4 * i + c] = static_cast<float>(colours[i][c]);
    bands[4 * i + 3] = 1.0f;
  }
  glTextureSubImage1D(m.band_table.get(), 0, 0, kMaxBands, GL_RGBA, GL_FLOAT, bands.data());
  glDisable(GL_SCISSOR_TEST);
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
  m.store_gl.bind(0, kLayersBinding);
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
  frame.bounds = bounds;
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
  if (ms.grid && !bounds.empty()) {
    frame.grid_depth_m = ms.grid_depth_m.value_or(-0.5 * (bounds.min.z + bounds.max.z));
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
  const bool outlined = settings.outlines.enabled && m.outline_composite_program;
  const GLuint program = outlined ? m.outline_composite_program.get() : m.composite_program.get();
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
    glUniform4i(glGetUniformLocation(program, "u_outline_rect"), m.outline_rect[0],
                m.outline_rect[1], m.outline_rect[2], m.outline_rect[3]);
    glBindTextureUnit(1, m.membership.texture.get());
    glBindTextureUnit(2, m.blurred.texture.get());
    glBindTextureUnit(3, m.dilated.texture.get());
    glBindTextureUnit(4, m.band_table.get());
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
