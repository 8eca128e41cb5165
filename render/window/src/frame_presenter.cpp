#include "echoslice/render/window/frame_presenter.hpp"

#include <algorithm>
#include <cmath>

#include "gl/gl_objects.hpp"

namespace echoslice::render {

struct FramePresenter::Impl {
  detail::GLTexture texture;
  detail::GLFramebuffer framebuffer = detail::create_framebuffer();
  std::uint32_t width = 0;
  std::uint32_t height = 0;
};

FramePresenter::FramePresenter() : impl_(std::make_unique<Impl>()) {}
FramePresenter::~FramePresenter() = default;

void FramePresenter::upload(const io::RgbaImage& image) {
  Impl& m = *impl_;
  if (image.width != m.width || image.height != m.height || !m.texture) {
    m.texture = detail::create_texture(GL_TEXTURE_2D);
    glTextureStorage2D(m.texture.get(), 1, GL_RGBA8, static_cast<GLsizei>(image.width),
                       static_cast<GLsizei>(image.height));
    glNamedFramebufferTexture(m.framebuffer.get(), GL_COLOR_ATTACHMENT0, m.texture.get(), 0);
    m.width = image.width;
    m.height = image.height;
  }
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  glTextureSubImage2D(m.texture.get(), 0, 0, 0, static_cast<GLsizei>(image.width),
                      static_cast<GLsizei>(image.height), GL_RGBA, GL_UNSIGNED_BYTE,
                      image.pixels.data());
}

PresentedRect FramePresenter::draw(std::uint32_t window_width, std::uint32_t window_height) {
  Impl& m = *impl_;
  glBindFramebuffer(GL_DRAW_FRAMEBUFFER, 0);
  glViewport(0, 0, static_cast<GLsizei>(window_width), static_cast<GLsizei>(window_height));
  glClearColor(0.0f, 0.0f, 0.0f, 1.0f);
  glClear(GL_COLOR_BUFFER_BIT);
  if (!m.texture) return {};
  const PresentedRect rect = fit_rect(m.width, m.height, window_width, window_height);
  // Window rows from the top → GL rows from the bottom; the image's row 0 (its top) is the
  // texture's row 0, so the blit's destination runs top to bottom to flip it.
  const auto x0 = static_cast<GLint>(std::lround(rect.x));
  const auto x1 = static_cast<GLint>(std::lround(rect.x + rect.width));
  const auto top = static_cast<GLint>(std::lround(window_height - rect.y));
  const auto bottom = static_cast<GLint>(std::lround(window_height - rect.y - rect.height));
  glBlitNamedFramebuffer(m.framebuffer.get(), 0, 0, 0, static_cast<GLint>(m.width),
                         static_cast<GLint>(m.height), x0, top, x1, bottom, GL_COLOR_BUFFER_BIT,
                         GL_LINEAR);
  return rect;
}

}  // namespace echoslice::render
