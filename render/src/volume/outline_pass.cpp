#include "volume/outline_pass.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "echoslice/render/core/measures.hpp"
#include "gl/shader_program.hpp"

namespace echoslice::render::detail {

void OutlinePass::ensure(std::uint32_t width, std::uint32_t height) {
  if (!dilate_rows_program) {
    auto image_pass = [](const char* file, std::vector<std::string> defines) {
      return build_program({{GL_VERTEX_SHADER, "fullscreen.vert"}, {GL_FRAGMENT_SHADER, file}},
                           defines);
    };
    dilate_rows_program = image_pass("outline_dilate.frag", {"ROWS"});
    dilate_columns_program = image_pass("outline_dilate.frag", {});
    blur_rows_program = image_pass("outline_blur.frag", {"HORIZONTAL"});
    blur_columns_program = image_pass("outline_blur.frag", {});
    composite_program = image_pass("composite.frag", {"OUTLINES"});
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
  auto pass = [&](GLuint program, Target& target, GLuint input, GLuint second) {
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
  pass(dilate_rows_program.get(), nearest_in_row, membership.texture.get(), 0);
  pass(dilate_columns_program.get(), dilated, nearest_in_row.texture.get(), 0);
  pass(blur_rows_program.get(), blurred_rows, membership.texture.get(), dilated.texture.get());
  pass(blur_columns_program.get(), blurred, blurred_rows.texture.get(), dilated.texture.get());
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
