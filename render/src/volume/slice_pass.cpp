#include "volume/slice_pass.hpp"

#include <algorithm>

#include "bindings.h"
#include "echoslice/io/core/assert.hpp"
#include "gl/shader_program.hpp"

namespace echoslice::render::detail {

namespace {

glm::mat4 to_float(const glm::dmat4& m) { return glm::mat4(m); }

// Front to back, premultiplied: dst += (1 − dst.a)·src (the under operator).
void enable_under_blending() {
  glEnable(GL_BLEND);
  glBlendEquation(GL_FUNC_ADD);
  glBlendFuncSeparate(GL_ONE_MINUS_DST_ALPHA, GL_ONE, GL_ONE_MINUS_DST_ALPHA, GL_ONE);
}

}  // namespace

SliceVariant SliceVariant::for_drawn(const VisibleSet& visible, const ScanStoreGL& store,
                                     bool shaded, bool outlined) {
  return {shaded,
          outlined,
          visible.drawn_mixed_faces > 0,
          visible.drawn_fan_faces,
          visible.drawn_cartesian_faces,
          store.has_seabed()};
}

std::size_t SliceVariant::index() const {
  return (shadows ? 1u : 0u) | (outlines ? 2u : 0u) | (mixed_faces ? 4u : 0u) |
         (fan_faces ? 8u : 0u) | (cartesian_faces ? 16u : 0u) | (seabed ? 32u : 0u);
}

std::vector<std::string> SliceVariant::defines() const {
  std::vector<std::string> defines = {"SLICE"};  // common.glsl's SliceFrame block
  if (shadows) defines.push_back("SHADOWS");
  if (outlines) defines.push_back("OUTLINES");
  if (mixed_faces) defines.push_back("MIXED_FACES");
  if (fan_faces) defines.push_back("FAN_FACES");
  if (cartesian_faces) defines.push_back("CARTESIAN_FACES");
  if (seabed) defines.push_back("SEABED");
  return defines;
}

SliceFrame slice_frame_values(const RenderSettings& settings, const FramePlan& plan,
                              const ScanStoreGL& store, std::uint32_t layers) {
  SliceFrame frame;
  frame.view_projection = to_float(plan.projection * plan.view);
  frame.view = to_float(plan.view);
  frame.texture_size = {static_cast<float>(store.width()), static_cast<float>(store.height()),
                        static_cast<float>(store.layer_count())};
  frame.first_depth = static_cast<float>(plan.first_depth());
  frame.viewport = {static_cast<float>(settings.width), static_cast<float>(settings.height)};
  frame.tan_half_fov = {static_cast<float>(plan.tan_half_fov * plan.aspect),
                        static_cast<float>(plan.tan_half_fov)};
  frame.spacing = static_cast<float>(plan.spacing);
  frame.plane_count = static_cast<std::int32_t>(plan.planes);
  frame.back_to_front = plan.back_to_front ? 1u : 0u;
  frame.layers = static_cast<std::int32_t>(layers);
  frame.spacing_ratio = static_cast<float>(plan.spacing / settings.transfer.reference_spacing_m());
  frame.perspective = plan.perspective ? 1u : 0u;
  frame.seabed_style = static_cast<std::int32_t>(settings.seabed_style);
  frame.overwrite = settings.compositing == Compositing::Overwrite ? 1u : 0u;
  frame.threshold = static_cast<float>(settings.outlines.threshold);
  frame.outline_window =
      static_cast<float>(settings.outlines.bands * settings.outlines.band_duration_s);
  return frame;
}

SlicePass::SlicePass() {
  floor_.program =
      build_program({{GL_VERTEX_SHADER, "floor.vert"}, {GL_FRAGMENT_SHADER, "floor.frag"}});
  const UniformLocations uniforms(floor_.program.get());
  floor_.half_extent = uniforms.required("u_half_extent");
  floor_.plane_count = uniforms.required("u_plane_count");
  floor_.volume = uniforms.required("u_volume");
}

void SlicePass::ensure(std::uint32_t width, std::uint32_t height) {
  if (width == width_ && height == height_ && accumulation_fbo_) return;
  const auto w = static_cast<GLsizei>(width);
  const auto h = static_cast<GLsizei>(height);
  accumulation_ = create_texture(GL_TEXTURE_2D);
  glTextureStorage2D(accumulation_.get(), 1, GL_RGBA32F, w, h);
  depth_ = create_texture(GL_TEXTURE_2D);
  glTextureStorage2D(depth_.get(), 1, GL_DEPTH_COMPONENT32F, w, h);
  accumulation_fbo_ = create_framebuffer();
  glNamedFramebufferTexture(accumulation_fbo_.get(), GL_COLOR_ATTACHMENT0, accumulation_.get(), 0);
  glNamedFramebufferTexture(accumulation_fbo_.get(), GL_DEPTH_ATTACHMENT, depth_.get(), 0);
  const GLenum status = glCheckNamedFramebufferStatus(accumulation_fbo_.get(), GL_FRAMEBUFFER);
  ECHOSLICE_ASSERT(status == GL_FRAMEBUFFER_COMPLETE, "framebuffer incomplete");
  width_ = width;
  height_ = height;
}

void SlicePass::begin_accumulation(const RenderSettings& settings) {
  glViewport(0, 0, static_cast<GLsizei>(settings.width), static_cast<GLsizei>(settings.height));
  glBindFramebuffer(GL_FRAMEBUFFER, accumulation_fbo_.get());
  const float clear_colour[4] = {0.0f, 0.0f, 0.0f, 0.0f};
  glClearNamedFramebufferfv(accumulation_fbo_.get(), GL_COLOR, 0, clear_colour);
  const float clear_depth = 1.0f;
  glClearNamedFramebufferfv(accumulation_fbo_.get(), GL_DEPTH, 0, &clear_depth);
}

void SlicePass::select_targets(GLuint fbo, bool shaded, GLuint membership) {
  const bool outlined = membership != 0;
  if (outlined) glNamedFramebufferTexture(fbo, GL_COLOR_ATTACHMENT2, membership, 0);
  const GLenum buffers[3] = {GL_COLOR_ATTACHMENT0,
                             shaded ? GLenum{GL_COLOR_ATTACHMENT1} : GLenum{GL_NONE},
                             outlined ? GLenum{GL_COLOR_ATTACHMENT2} : GLenum{GL_NONE}};
  glNamedFramebufferDrawBuffers(fbo, outlined ? 3 : (shaded ? 2 : 1), buffers);
}

void SlicePass::upload_work_list(const std::vector<std::array<std::uint32_t, 2>>& work) {
  if (!work_list_) work_list_ = create_buffer();
  glNamedBufferData(work_list_.get(),
                    static_cast<GLsizeiptr>(std::max<std::size_t>(work.size(), 1) * 8),
                    work.empty() ? nullptr : work.data(), GL_STREAM_DRAW);
}

GLuint SlicePass::use_program(const SliceVariant& variant, const SliceFrame& frame) {
  GLProgram& program = programs_[variant.index()];
  if (!program) {
    program = build_program({{GL_VERTEX_SHADER, "slice.vert"},
                             {GL_GEOMETRY_SHADER, "slice.geom"},
                             {GL_FRAGMENT_SHADER, "slice.frag"}},
                            variant.defines());
    check_slice_frame_layout(program.get());
  }
  if (!frame_buffer_) frame_buffer_ = create_buffer();
  glNamedBufferData(frame_buffer_.get(), sizeof(SliceFrame), &frame, GL_STREAM_DRAW);
  glBindBufferBase(GL_UNIFORM_BUFFER, ECHOSLICE_SLICE_FRAME_BINDING, frame_buffer_.get());
  glUseProgram(program.get());
  return program.get();
}

void SlicePass::bind_state(const SliceInputs& inputs) const {
  inputs.store.bind(ECHOSLICE_VOLUME_UNIT, ECHOSLICE_LAYERS_BINDING);
  if (inputs.store.has_seabed()) inputs.store.bind_seabed(ECHOSLICE_SEABED_UNIT);
  glBindTextureUnit(ECHOSLICE_TRANSFER_UNIT, inputs.visible.transfer.get());
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, ECHOSLICE_HEXAHEDRA_BINDING,
                   inputs.visible.hexahedra.get());
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, ECHOSLICE_WORK_LIST_BINDING, work_list_.get());
  glEnablei(GL_BLEND, 0);
  glBlendEquationi(0, GL_FUNC_ADD);
  if (inputs.back_to_front) {  // premultiplied over: dst = src + (1 − src.a)·dst
    glBlendFuncSeparatei(0, GL_ONE, GL_ONE_MINUS_SRC_ALPHA, GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
  } else {  // under: dst += (1 − dst.a)·src
    glBlendFuncSeparatei(0, GL_ONE_MINUS_DST_ALPHA, GL_ONE, GL_ONE_MINUS_DST_ALPHA, GL_ONE);
  }
  if (inputs.overwrite) {
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LESS);
    glDepthMask(GL_TRUE);
  } else {
    glDisable(GL_DEPTH_TEST);
  }
  if (inputs.outlined) {  // membership and the newest stamp along the ray
    glEnablei(GL_BLEND, 2);
    glBlendEquationi(2, GL_MAX);
    glBlendFunci(2, GL_ONE, GL_ONE);
  }
  glBindVertexArray(inputs.empty_vao);
}

void SlicePass::draw(const SliceInputs& inputs, const SliceVariant& variant,
                     const SliceFrame& frame, std::size_t items) {
  use_program(variant, frame);
  bind_state(inputs);
  // One draw call for the frame, in compositing order.
  glDrawArrays(GL_POINTS, 0, static_cast<GLsizei>(items));
  glDisable(GL_BLEND);
  glDisable(GL_DEPTH_TEST);
}

void SlicePass::draw_floor(const RenderSettings& settings, float half_extent, std::uint32_t planes,
                           const ScanStoreGL& store, GLuint empty_vao) {
  begin_accumulation(settings);
  glUseProgram(floor_.program.get());
  glUniform2f(floor_.half_extent, half_extent, half_extent);
  glUniform1i(floor_.plane_count, static_cast<GLint>(std::max(planes, 1u)));
  glUniform1i(floor_.volume, 0);
  store.bind(ECHOSLICE_VOLUME_UNIT, ECHOSLICE_LAYERS_BINDING);
  enable_under_blending();
  glBindVertexArray(empty_vao);
  glDrawArraysInstanced(GL_TRIANGLE_STRIP, 0, 4, static_cast<GLsizei>(planes));
  glDisable(GL_BLEND);
}

}  // namespace echoslice::render::detail
