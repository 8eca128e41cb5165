#include "volume/shading_pass.hpp"

#include <algorithm>
#include <string>
#include <vector>

#include "bindings.h"
#include "gl/shader_program.hpp"

namespace echoslice::render::detail {

namespace {

constexpr int kKernelTapsPerAxis = 21;

ShadingPass::BlurProgram build_blur_program(bool stencil) {
  ShadingPass::BlurProgram p;
  p.program = build_program(
      {{GL_VERTEX_SHADER, "fullscreen.vert"}, {GL_FRAGMENT_SHADER, "occlusion_blur.frag"}},
      stencil ? std::vector<std::string>{"STENCIL"} : std::vector<std::string>{});
  const UniformLocations uniforms(p.program.get());
  p.occlusion = uniforms.required("u_occlusion");
  if (stencil) {
    p.grid = uniforms.required("u_grid");
    p.stencil = uniforms.required("u_stencil");
  } else {
    p.grid = uniforms.optional("u_grid");  // declared, read only by the stencil
    p.size = uniforms.required("u_size");
    p.tap_count = uniforms.required("u_tap_count");
    p.taps = uniforms.required("u_taps");
  }
  return p;
}

ShadingPass::AccumulateProgram build_accumulate_program() {
  ShadingPass::AccumulateProgram p;
  p.program = build_program(
      {{GL_VERTEX_SHADER, "fullscreen.vert"}, {GL_FRAGMENT_SHADER, "occlusion_accumulate.frag"}});
  const UniformLocations uniforms(p.program.get());
  p.blurred = uniforms.required("u_blurred");
  p.alpha = uniforms.required("u_alpha");
  p.frame_size = uniforms.required("u_frame_size");
  p.frame_centre = uniforms.required("u_frame_centre");
  p.grid_origin = uniforms.required("u_grid_origin");
  p.grid_texel = uniforms.required("u_grid_texel");
  p.pixels_per_metre = uniforms.required("u_pixels_per_metre");
  p.step_drift = uniforms.required("u_step_drift");
  return p;
}

}  // namespace

void ShadingPass::ensure(std::uint32_t width, std::uint32_t height, GLuint accumulation,
                         GLuint depth) {
  if (!blur_program.program) {
    blur_program = build_blur_program(false);
    stencil_blur_program = build_blur_program(true);
    accumulate_program = build_accumulate_program();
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
    glNamedFramebufferTexture(shaded_fbo.get(), GL_COLOR_ATTACHMENT0, accumulation, 0);
    glNamedFramebufferTexture(shaded_fbo.get(), GL_COLOR_ATTACHMENT1, step_alpha.get(), 0);
    glNamedFramebufferTexture(shaded_fbo.get(), GL_DEPTH_ATTACHMENT, depth, 0);
    const GLenum buffers[2] = {GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1};
    glNamedFramebufferDrawBuffers(shaded_fbo.get(), 2, buffers);
    ECHOSLICE_ASSERT(
        glCheckNamedFramebufferStatus(shaded_fbo.get(), GL_FRAMEBUFFER) == GL_FRAMEBUFFER_COMPLETE,
        "shaded framebuffer incomplete");
    shaded_width = width;
    shaded_height = height;
  }
}

void ShadingPass::set_linear_zero_border(GLuint texture) {
  const float zero[4] = {0.0f, 0.0f, 0.0f, 0.0f};
  glTextureParameteri(texture, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
  glTextureParameteri(texture, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  glTextureParameteri(texture, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_BORDER);
  glTextureParameteri(texture, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_BORDER);
  glTextureParameterfv(texture, GL_TEXTURE_BORDER_COLOR, zero);
}

void ShadingPass::ensure_occlusion_grid(std::uint32_t width, std::uint32_t height) {
  if (width <= occlusion_width && height <= occlusion_height && occlusion[0]) return;
  occlusion_width = std::max(occlusion_width, (width + 63) / 64 * 64);
  occlusion_height = std::max(occlusion_height, (height + 63) / 64 * 64);
  for (int i = 0; i < 2; ++i) {
    occlusion[i] = create_texture(GL_TEXTURE_2D);
    glTextureStorage2D(occlusion[i].get(), 1, GL_R32F, static_cast<GLsizei>(occlusion_width),
                       static_cast<GLsizei>(occlusion_height));
    set_linear_zero_border(occlusion[i].get());  // beyond the grid nothing occludes
    occlusion_fbo[i] = create_framebuffer();
    glNamedFramebufferTexture(occlusion_fbo[i].get(), GL_COLOR_ATTACHMENT0, occlusion[i].get(), 0);
    ECHOSLICE_ASSERT(glCheckNamedFramebufferStatus(occlusion_fbo[i].get(), GL_FRAMEBUFFER) ==
                         GL_FRAMEBUFFER_COMPLETE,
                     "occlusion framebuffer incomplete");
  }
}

void ShadingPass::upload_shadow_table(const ShadowTransferFunction& function) {
  const bool same =
      shadow_table_space == function.colour_space() &&
      std::equal(shadow_table_points.begin(), shadow_table_points.end(), function.points().begin(),
                 function.points().end(), [](const ShadowPoint& a, const ShadowPoint& b) {
                   return a.shadowiness == b.shadowiness && a.colour == b.colour &&
                          a.blend == b.blend;
                 });
  if (same && !shadow_table_points.empty()) return;
  const std::vector<float> values = function.tabulate(kShadowTableSize);
  glTextureSubImage1D(shadow_table.get(), 0, 0, kShadowTableSize, GL_RGBA, GL_FLOAT, values.data());
  shadow_table_points = function.points();
  shadow_table_space = function.colour_space();
}

const OcclusionKernel& ShadingPass::kernel_for(const Light& light, double distance) {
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

void ShadingPass::add_to_slice_frame(const RenderSettings& settings, const FramePlan& plan,
                                     SliceFrame& frame) const {
  const ShadingPlan& shading = *plan.shading;
  frame.frame_centre = {0.5f * static_cast<float>(settings.width),
                        0.5f * static_cast<float>(settings.height)};
  frame.focal_px = static_cast<float>(shading.focal_px);
  frame.drift = {static_cast<float>(shading.drift.x), static_cast<float>(shading.drift.y)};
  frame.traversal_sign = static_cast<float>(shading.sign);
  frame.reference_s = static_cast<float>(shading.reference_s);
  frame.grid_origin = {static_cast<float>(shading.grid_origin.x),
                       static_cast<float>(shading.grid_origin.y)};
  frame.grid_texel = static_cast<float>(shading.texel);
  frame.grid_size = {static_cast<float>(occlusion_width), static_cast<float>(occlusion_height)};
}

void ShadingPass::run(const RenderSettings& settings, const FramePlan& plan,
                      const std::array<GLint, 4>& frame_rect, GLuint slice, GLuint empty_vao,
                      const std::function<void()>& set_slice_state) {
  const std::uint32_t planes = plan.planes;
  const bool perspective = plan.perspective;
  const ShadingPlan& shading = *plan.shading;
  const double sign = shading.sign;
  const double reference_s = shading.reference_s;
  const glm::dvec2 drift = shading.drift;
  const double texel = shading.texel;
  const glm::dvec2 grid_origin = shading.grid_origin;
  const auto gw = static_cast<GLsizei>(shading.grid_width);
  const auto gh = static_cast<GLsizei>(shading.grid_height);
  const std::uint32_t per_step = shading.planes_per_step;
  const std::uint32_t steps = shading.steps;
  const auto& stencil = shading.stencil;
  std::array<float, 9> stencil_weights{};
  std::array<float, 4 * kMaxKernelTaps> taps{};
  GLint tap_count = 0;
  if (stencil) {
    for (std::size_t k = 0; k < 9; ++k) stencil_weights[k] = static_cast<float>((*stencil)[k]);
  } else {
    for (const std::array<double, 3>& tap : shading.taps) {
      taps[4 * tap_count + 0] = static_cast<float>(tap[0]);
      taps[4 * tap_count + 1] = static_cast<float>(tap[1]);
      taps[4 * tap_count + 2] = static_cast<float>(tap[2]);
      ++tap_count;
    }
  }

  const auto aw = static_cast<float>(occlusion_width);
  const auto ah = static_cast<float>(occlusion_height);
  const float zero[4] = {0.0f, 0.0f, 0.0f, 0.0f};
  for (int i = 0; i < 2; ++i) glClearNamedFramebufferfv(occlusion_fbo[i].get(), GL_COLOR, 0, zero);
  glClearNamedFramebufferfv(shaded_fbo.get(), GL_COLOR, 1, zero);
  // Polygons cover only where the bounds project: each step clears its opacity there only.
  const auto [x0, y0, x1, y1] = frame_rect;

  const glm::vec2 frame_centre(0.5f * static_cast<float>(settings.width),
                               0.5f * static_cast<float>(settings.height));
  const BlurProgram& blur_uniforms = stencil ? stencil_blur_program : blur_program;
  const GLuint blur = blur_uniforms.program.get();
  glUseProgram(blur);
  glUniform1i(blur_uniforms.occlusion, 0);
  glUniform2i(blur_uniforms.grid, gw, gh);
  if (stencil) {
    glUniform1fv(blur_uniforms.stencil, 9, stencil_weights.data());
  } else {
    glUniform2f(blur_uniforms.size, aw, ah);
    glUniform1i(blur_uniforms.tap_count, tap_count);
    glUniform4fv(blur_uniforms.taps, kMaxKernelTaps, taps.data());
  }
  const AccumulateProgram& a = accumulate_program;
  const GLuint accumulate = a.program.get();
  glUseProgram(accumulate);
  glUniform1i(a.blurred, 0);
  glUniform1i(a.alpha, 1);
  glUniform2f(a.frame_size, static_cast<float>(settings.width),
              static_cast<float>(settings.height));
  glUniform2f(a.frame_centre, frame_centre.x, frame_centre.y);
  glUniform2f(a.grid_origin, static_cast<float>(grid_origin.x), static_cast<float>(grid_origin.y));
  glUniform1f(a.grid_texel, static_cast<float>(texel));
  int current = 0;        // occlusion[current] holds O of the last step
  bool occluded = false;  // whether any step has added opacity to O yet
  for (std::uint32_t step = 0; step < steps; ++step) {
    const std::uint32_t t0 = step * per_step;
    const std::uint32_t t1 = std::min(t0 + per_step, planes);
    const GLint first_item = static_cast<GLint>(plan.step_starts[t0]);
    const auto items = static_cast<GLsizei>(plan.step_starts[t1] - plan.step_starts[t0]);
    const int blurred = 1 - current;
    if (occluded) {  // B = G_ε * O, else B stays 0
      // The previous step had per_step planes (only the last step may have fewer).
      glDisable(GL_BLEND);
      glDisable(GL_DEPTH_TEST);
      glDisable(GL_SCISSOR_TEST);
      glBindFramebuffer(GL_FRAMEBUFFER, occlusion_fbo[blurred].get());
      glViewport(0, 0, gw, gh);
      glUseProgram(blur);
      glBindTextureUnit(0, occlusion[current].get());
      glBindVertexArray(empty_vao);
      glDrawArrays(GL_TRIANGLES, 0, 3);
    }
    if (items == 0) {  // O = B
      if (occluded) current = blurred;
      continue;
    }
    glBindFramebuffer(GL_FRAMEBUFFER, shaded_fbo.get());
    glViewport(0, 0, static_cast<GLsizei>(settings.width), static_cast<GLsizei>(settings.height));
    glEnable(GL_SCISSOR_TEST);
    glScissor(x0, y0, x1 - x0, y1 - y0);
    glClearBufferfv(GL_COLOR, 1, zero);
    glUseProgram(slice);
    set_slice_state();
    glEnablei(GL_BLEND, 1);
    glBlendEquationi(1, GL_FUNC_ADD);
    glBlendFunci(1, GL_ONE, GL_ONE);
    glBindTextureUnit(ECHOSLICE_OCCLUSION_UNIT, occlusion[blurred].get());
    glBindTextureUnit(ECHOSLICE_SHADOW_TRANSFER_UNIT, shadow_table.get());
    glDrawArrays(GL_POINTS, first_item, items);

    glDisable(GL_BLEND);
    glDisable(GL_DEPTH_TEST);
    glDisable(GL_SCISSOR_TEST);
    glBindFramebuffer(GL_FRAMEBUFFER, occlusion_fbo[current].get());
    glViewport(0, 0, gw, gh);
    glUseProgram(accumulate);
    const double middle = plan.plane_depth(0.5 * (t0 + t1 - 1));
    glUniform1f(a.pixels_per_metre,
                static_cast<float>(shading.pixels_per_metre(perspective, middle)));
    const glm::dvec2 step_drift = (sign * middle - reference_s) * drift;
    glUniform2f(a.step_drift, static_cast<float>(step_drift.x), static_cast<float>(step_drift.y));
    glBindTextureUnit(0, occlusion[blurred].get());
    glBindTextureUnit(1, step_alpha.get());
    glBindVertexArray(empty_vao);
    glDrawArrays(GL_TRIANGLES, 0, 3);
    occluded = true;
  }
  glDisable(GL_SCISSOR_TEST);
  glViewport(0, 0, static_cast<GLsizei>(settings.width), static_cast<GLsizei>(settings.height));
}

}  // namespace echoslice::render::detail
