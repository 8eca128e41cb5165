#pragma once
// Shows a rendered frame (an RGBA image, row 0 at the top) in the current window's
// framebuffer, scaled to fit with its aspect kept and bars of the clear colour beside it: the
// viewer's display of frames rendered on another thread or another machine.

#include <cstdint>
#include <memory>

#include "echoslice/io/core/rgba_image.hpp"
#include "echoslice/render/core/window_input.hpp"

namespace echoslice::render {

class FramePresenter {
 public:
  FramePresenter();  // needs a current GL context
  ~FramePresenter();
  FramePresenter(const FramePresenter&) = delete;
  FramePresenter& operator=(const FramePresenter&) = delete;

  // Uploads a new frame (one texture upload; the texture grows only when the size changes).
  void upload(const io::RgbaImage& image);
  // Clears the window's framebuffer and draws the last uploaded frame fitted into it.
  PresentedRect draw(std::uint32_t window_width, std::uint32_t window_height);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace echoslice::render
