#include "volume/outline_pass.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "echoslice/render/core/measures.hpp"
#include "gl/shader_program.hpp"

namespace echoslice::render::detail {

namespace {

GLProgram image_pass(const char* file, const std::vector<std::string>& defines) {
  return build_program({{GL_VERTEX_SHADER, "fullscreen.vert"}, {GL_FRAGMENT_SHADER, file}},
                       defines);
}

OutlinePass::ImageProgram dilate_program(const std::vector<std::string>& defines) {
  OutlinePass::ImageProgram p;
  p.program = image_pass("outline_dilate.frag", defines);
  const UniformLocations uniforms(p.program.get());
  p.input = uniforms.required("u_input");
  p.radius = uniforms.required("u_radius");
  p.frame = uniforms.required("u_frame");
  return p;
}

OutlinePass::ImageProgram blur_program(const std::vector<std::string>& defines) {
  OutlinePass::ImageProgram p;
  p.program = image_pass("outline_blur.frag", defines);
  const UniformLocations uniforms(p.program.get());
  p.membership = uniforms.required("u_membership");
  p.dilated = uniforms.required("u_dilated");
  p.radius = uniforms.required("u_radius");
  p.frame = uniforms.required("u_frame");
  p.scale = uniforms.required("u_scale");
  return p;
}

}  // namespace

void OutlinePass::ensure(std::uint32_t width, std::uint32_t height) {
  if (!dilate_rows_program.program) {
    dilate_rows_program = dilate_program({"ROWS"});
    dilate_columns_program = dilate_program({});
    blur_rows_program = blur_program({"HORIZONTAL"});
    blur_columns_program = blur_program({});
    band_table = create_texture(GL_TEXTURE_1D);
    glTextureStorage1D(band_table.get(), 1, GL_RGBA32F, kMaxBands);
    glTextureParameteri(band_table.get(), GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTextureParameteri(band_table.get(), GL_TEXTURE_MAG_FILTER, GL_NEAREST);
  }
  if (width_ == width && height_ == height && membership.texture) return;
  auto target = [&](Target& t, GLenum format) {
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
  width_ = width;
  height_ = height;
}

void OutlinePass::run(const RenderSettings& settings, const std::array<GLint, 4>& frame_rect,
                      GLuint empty_vao) {
  const OutlineSettings& o = settings.outlines;
  const auto radius = static_cast<GLint>(std::ceil(o.scale_px));
  const GLint frame[2] = {static_cast<GLint>(settings.width), static_cast<GLint>(settings.height)};
  glDisable(GL_BLEND);
  glDisable(GL_DEPTH_TEST);
  // Only around the bounds' projection, the band's radius beyond it; the composite ignores
  // the (stale) rest.
  auto& r = rect;
  r = {std::max(frame_rect[0] - radius, 0), std::max(frame_rect[1] - radius, 0),
       std::min(frame_rect[2] + radius, frame[0]), std::min(frame_rect[3] + radius, frame[1])};
  glEnable(GL_SCISSOR_TEST);
  glScissor(r[0], r[1], r[2] - r[0], r[3] - r[1]);
  glViewport(0, 0, frame[0], frame[1]);
  glBindVertexArray(empty_vao);
  auto pass = [&](const ImageProgram& p, Target& target, GLuint input, GLuint second) {
    glBindFramebuffer(GL_FRAMEBUFFER, target.fbo.get());
    glUseProgram(p.program.get());
    glUniform1i(p.radius, radius);
    glUniform2i(p.frame, frame[0], frame[1]);
    glUniform1f(p.scale, static_cast<float>(o.scale_px));
    glUniform1i(p.input, 0);
    glUniform1i(p.membership, 0);
    glUniform1i(p.dilated, 1);
    glBindTextureUnit(0, input);
    glBindTextureUnit(1, second);
    glDrawArrays(GL_TRIANGLES, 0, 3);
  };
  // Dilate the stamps into a band of the largest radius, then blur the membership.
  pass(dilate_rows_program, nearest_in_row, membership.texture.get(), 0);
  pass(dilate_columns_program, dilated, nearest_in_row.texture.get(), 0);
  pass(blur_rows_program, blurred_rows, membership.texture.get(), dilated.texture.get());
  pass(blur_columns_program, blurred, blurred_rows.texture.get(), dilated.texture.get());
  std::vector<glm::dvec3> colours =
      o.band_colours.empty() ? default_band_colours(o.bands) : o.band_colours;
  std::vector<float> bands(4 * kMaxBands, 0.0f);
  for (std::size_t i = 0; i < colours.size() && i < kMaxBands; ++i) {
    for (int c = 0; c < 3; ++c) bands[4 * i + c] = static_cast<float>(colours[i][c]);
    bands[4 * i + 3] = 1.0f;
  }
  glTextureSubImage1D(band_table.get(), 0, 0, kMaxBands, GL_RGBA, GL_FLOAT, bands.data());
  glDisable(GL_SCISSOR_TEST);
}

}  // namespace echoslice::render::detail
