#include "volume/composite_pass.hpp"

#include <algorithm>
#include <array>
#include <cstddef>
#include <string>
#include <vector>

#include "echoslice/io/core/assert.hpp"
#include "gl/shader_program.hpp"

namespace echoslice::render::detail {

CompositePass::Program CompositePass::build(bool outlines, bool scaled) {
  Program p;
  std::vector<std::string> defines;
  if (outlines) defines.push_back("OUTLINES");
  if (scaled) defines.push_back("SCALED");
  p.program = build_program(
      {{GL_VERTEX_SHADER, "fullscreen.vert"}, {GL_FRAGMENT_SHADER, "composite.frag"}}, defines);
  const UniformLocations uniforms(p.program.get());
  p.accumulated = uniforms.required("u_accumulated");
  p.background = uniforms.required("u_background");
  if (outlines) {
    p.membership = uniforms.required("u_membership");
    p.blurred = uniforms.required("u_blurred");
    p.dilated = uniforms.required("u_dilated");
    p.bands = uniforms.required("u_bands");
    p.band_count = uniforms.required("u_band_count");
    p.outline_rect = uniforms.required("u_outline_rect");
  }
  return p;
}

CompositePass::CompositePass() : plain_(build(false, false)) {}

void CompositePass::ensure(std::uint32_t width, std::uint32_t height) {
  if (width == width_ && height == height_ && output_fbo_) return;
  output_ = create_texture(GL_TEXTURE_2D);
  glTextureStorage2D(output_.get(), 1, GL_RGBA8, static_cast<GLsizei>(width),
                     static_cast<GLsizei>(height));
  output_fbo_ = create_framebuffer();
  glNamedFramebufferTexture(output_fbo_.get(), GL_COLOR_ATTACHMENT0, output_.get(), 0);
  const GLenum status = glCheckNamedFramebufferStatus(output_fbo_.get(), GL_FRAMEBUFFER);
  ECHOSLICE_ASSERT(status == GL_FRAMEBUFFER_COMPLETE, "framebuffer incomplete");
  width_ = width;
  height_ = height;
}

void CompositePass::draw(const RenderSettings& settings, GLuint accumulation,
                         const OutlinePass* outlines, GLuint empty_vao, bool scaled) {
  glBindFramebuffer(GL_FRAMEBUFFER, output_fbo_.get());
  Program& p = scaled ? (outlines ? scaled_outlined_ : scaled_) : (outlines ? outlined_ : plain_);
  if (!p.program) p = build(outlines != nullptr, scaled);
  glUseProgram(p.program.get());
  glUniform1i(p.accumulated, 0);
  glUniform3f(p.background, static_cast<float>(settings.background.r),
              static_cast<float>(settings.background.g), static_cast<float>(settings.background.b));
  glBindTextureUnit(0, accumulation);
  // Scaled up by the sampler (premultiplied colour filters correctly); the unscaled
  // composite reads texels and ignores the filter.
  const GLint filter = scaled ? GL_LINEAR : GL_NEAREST;
  glTextureParameteri(accumulation, GL_TEXTURE_MIN_FILTER, filter);
  glTextureParameteri(accumulation, GL_TEXTURE_MAG_FILTER, filter);
  glTextureParameteri(accumulation, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
  glTextureParameteri(accumulation, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
  if (outlines) {
    glUniform1i(p.membership, 1);
    glUniform1i(p.blurred, 2);
    glUniform1i(p.dilated, 3);
    glUniform1i(p.bands, 4);
    glUniform1i(p.band_count, static_cast<GLint>(settings.outlines.bands));
    const std::array<GLint, 4>& r = outlines->rect;
    glUniform4i(p.outline_rect, r[0], r[1], r[2], r[3]);
    glBindTextureUnit(1, outlines->membership.texture.get());
    glBindTextureUnit(2, outlines->blurred.texture.get());
    glBindTextureUnit(3, outlines->dilated.texture.get());
    glBindTextureUnit(4, outlines->band_table.get());
  }
  glBindVertexArray(empty_vao);
  glDrawArrays(GL_TRIANGLES, 0, 3);
}

io::RgbaImage CompositePass::read(std::uint32_t width, std::uint32_t height) {
  io::RgbaImage image;
  image.width = width;
  image.height = height;
  image.pixels.resize(std::size_t{width} * height * 4);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadPixels(0, 0, static_cast<GLsizei>(width), static_cast<GLsizei>(height), GL_RGBA,
               GL_UNSIGNED_BYTE, image.pixels.data());
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  // GL's row 0 is the bottom; images have row 0 at the top.
  const std::size_t row = std::size_t{width} * 4;
  for (std::uint32_t y = 0; y < height / 2; ++y) {
    std::swap_ranges(image.pixels.begin() + static_cast<std::ptrdiff_t>(y * row),
                     image.pixels.begin() + static_cast<std::ptrdiff_t>((y + 1) * row),
                     image.pixels.begin() + static_cast<std::ptrdiff_t>((height - 1 - y) * row));
  }
  return image;
}

void CompositePass::start_readback(std::uint32_t width, std::uint32_t height) {
  readback_.start(output_fbo_.get(), width, height);
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
}

}  // namespace echoslice::render::detail
