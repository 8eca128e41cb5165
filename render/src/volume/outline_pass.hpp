#pragma once
// Temporal outlines (docs/rendering.md, "Temporal outlines"): the membership/stamp target the
// slices write beside the colour (attachment 2 of both slice framebuffers), the image-space
// passes that dilate the stamps into bands and blur them, and the band colours the composite
// reads. Owns its targets, frame-sized. Render-thread only.

#include <array>
#include <cstdint>

#include "echoslice/render/core/render_settings.hpp"
#include "gl/gl_objects.hpp"

namespace echoslice::render::detail {

inline constexpr std::uint32_t kMaxBands = 16;  // outline.bands at most (the outline shaders)

struct OutlinePass {
  struct Target {
    GLTexture texture;
    GLFramebuffer fbo;
  };
  // One image pass's program and its uniforms' locations: a dilation has no scale and no
  // second input, a blur no u_input; those stay −1.
  struct ImageProgram {
    GLProgram program;
    GLint input = -1;
    GLint membership = -1;
    GLint dilated = -1;
    GLint radius = -1;
    GLint frame = -1;
    GLint scale = -1;
  };
  // Builds the programs on first use; the targets at the frame's size.
  void ensure(std::uint32_t width, std::uint32_t height);
  // Whether ensure() has run: the targets and the band table exist.
  bool ready() const { return static_cast<bool>(membership.texture); }
  // The passes over the slices' membership, within the frame's rectangle grown by the
  // band's radius (`rect`); the composite then reads `blurred` and the band table.
  void run(const RenderSettings& settings, const std::array<GLint, 4>& frame_rect,
           GLuint empty_vao);

  Target membership, nearest_in_row, dilated, blurred_rows, blurred;
  ImageProgram dilate_rows_program, dilate_columns_program, blur_rows_program, blur_columns_program;
  GLTexture band_table;
  // The passes' rectangle this frame (x0, y0, x1, y1); none when they did not run.
  std::array<GLint, 4> rect{0, 0, 0, 0};

 private:
  std::uint32_t width_ = 0;
  std::uint32_t height_ = 0;
};

}  // namespace echoslice::render::detail
