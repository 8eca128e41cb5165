#pragma once
// The composite and the readback: the accumulated (premultiplied) frame over the background
// into the RGBA8 output target, the temporal outlines over it where their passes ran; then
// read back at once (row 0 at the top) or started behind a fence (AsyncReadback). Owns the
// output target, the composite programs and the readback's buffers. Render-thread only.

#include <cstdint>

#include "echoslice/io/core/rgba_image.hpp"
#include "echoslice/render/core/render_settings.hpp"
#include "gl/async_readback.hpp"
#include "gl/gl_objects.hpp"
#include "volume/outline_pass.hpp"

namespace echoslice::render::detail {

class CompositePass {
 public:
  CompositePass();  // builds the plain program: needs a current GL context

  // The output target at the frame's size.
  void ensure(std::uint32_t width, std::uint32_t height);
  // Composites `accumulation` into the output target, which it leaves bound; with the
  // outlines' targets when `outlines` is not null (its passes' rectangle this frame).
  // `scaled`: the accumulation (and the outlines' targets) are smaller than the output, and
  // are scaled up to it (the volume bilinearly, premultiplied; the outlines by nearest texel).
  void draw(const RenderSettings& settings, GLuint accumulation, const OutlinePass* outlines,
            GLuint empty_vao, bool scaled);
  // The output target's pixels, row 0 at the top; unbinds it.
  io::RgbaImage read(std::uint32_t width, std::uint32_t height);
  // Starts reading the output target back behind a fence (readback()); unbinds it.
  void start_readback(std::uint32_t width, std::uint32_t height);
  AsyncReadback& readback() { return readback_; }
  const AsyncReadback& readback() const { return readback_; }

 private:
  // composite.frag and its uniforms' locations; the outlines' only with OUTLINES.
  struct Program {
    GLProgram program;
    GLint accumulated = -1;
    GLint background = -1;
    GLint membership = -1;
    GLint blurred = -1;
    GLint dilated = -1;
    GLint bands = -1;
    GLint band_count = -1;
    GLint outline_rect = -1;
  };
  static Program build(bool outlines, bool scaled);

  Program plain_;
  Program outlined_;  // built on the first composite with outlines
  Program scaled_;    // built on the first scaled composite, without and with outlines
  Program scaled_outlined_;
  GLFramebuffer output_fbo_;
  GLTexture output_;
  std::uint32_t width_ = 0;
  std::uint32_t height_ = 0;
  AsyncReadback readback_;
};

}  // namespace echoslice::render::detail
