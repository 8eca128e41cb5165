#pragma once
// Multidirectional occlusion shading (docs/rendering.md, "Shading"), created on the first
// shaded frame: the occlusion passes and their programs, a frame-sized opacity target beside
// the colour, two occlusion-grid buffers used in turn for O and B, the shadow colour table
// and the plane kernel G_ε. It runs the shaded slices step by step: before each step the
// occlusion O of the previous one is blurred into B; the step's planes are shaded by
// λ = 1 / (1 + B) and their opacity summed; then O = B + that opacity. Render-thread only.

#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <vector>

#include "echoslice/render/core/frame_plan.hpp"
#include "echoslice/render/core/occlusion_kernel.hpp"
#include "echoslice/render/core/render_settings.hpp"
#include "echoslice/render/core/shadow_transfer.hpp"
#include "gl/gl_objects.hpp"
#include "volume/slice_frame.hpp"

namespace echoslice::render::detail {

struct ShadingPass {
  // The programs and tables on first use; the opacity target and the shaded framebuffer
  // (the frame's colour and depth beside it) at the frame's size.
  void ensure(std::uint32_t width, std::uint32_t height, GLuint accumulation, GLuint depth);
  // The occlusion grid, allocated in steps of 64 texels so that a moving camera (whose grid
  // changes size slightly every frame) does not reallocate every frame.
  void ensure_occlusion_grid(std::uint32_t width, std::uint32_t height);
  // Tabulated (256 colour conversions) and uploaded only when the function changes.
  void upload_shadow_table(const ShadowTransferFunction& function);
  // G_ε for the light at `distance`, rebuilt only when either changes.
  const OcclusionKernel& kernel_for(const Light& light, double distance);
  // Shading's members of the slice program's frame values (after ensure_occlusion_grid).
  void add_to_slice_frame(const RenderSettings& settings, const FramePlan& plan,
                          SliceFrame& frame) const;
  // The shaded slices of `plan` (which has shading): `slice` is the shaded slice program, in
  // use with its frame values uploaded; `set_slice_state` binds what it samples and its
  // blending.
  void run(const RenderSettings& settings, const FramePlan& plan,
           const std::array<GLint, 4>& frame_rect, GLuint slice, GLuint empty_vao,
           const std::function<void()>& set_slice_state);

  // occlusion_blur.frag and its uniforms' locations: u_stencil with STENCIL, the taps'
  // without (where u_grid goes unused); the other variant's stay −1.
  struct BlurProgram {
    GLProgram program;
    GLint occlusion = -1;
    GLint grid = -1;
    GLint stencil = -1;
    GLint size = -1;
    GLint tap_count = -1;
    GLint taps = -1;
  };
  // occlusion_accumulate.frag and its uniforms' locations.
  struct AccumulateProgram {
    GLProgram program;
    GLint blurred = -1;
    GLint alpha = -1;
    GLint frame_size = -1;
    GLint frame_centre = -1;
    GLint grid_origin = -1;
    GLint grid_texel = -1;
    GLint pixels_per_metre = -1;
    GLint step_drift = -1;
  };

  BlurProgram blur_program;          // zero-mean elliptical taps, bilinear
  BlurProgram stencil_blur_program;  // the 9-point covariance stencil
  AccumulateProgram accumulate_program;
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

 private:
  static void set_linear_zero_border(GLuint texture);
};

}  // namespace echoslice::render::detail
