#pragma once
// The slice pass (Paper D, D.4): the frame's view-aligned planes cut through the drawn
// hexahedra, one point per (hexahedron, plane) pair of the work list, sampled and blended into
// the accumulation target in compositing order. Owns that target (colour and depth), the work
// list, the buffer of the SliceFrame block and one slice program per SliceVariant, built on
// first use; and the benchmark floor, drawn into the same target in the slices' place.
// Render-thread only.

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "echoslice/render/core/frame_plan.hpp"
#include "echoslice/render/core/render_settings.hpp"
#include "gl/gl_objects.hpp"
#include "volume/scan_store_gl.hpp"
#include "volume/slice_frame.hpp"
#include "volume/visible_set.hpp"

namespace echoslice::render::detail {

// The slice shaders' compile-time features (#defines). llvmpipe runs both sides of a
// branch, masked, even where every fragment takes the same side, so code a frame cannot
// reach is left out rather than branched around: the two-face sampling alone cost ~40 % of
// every frame (docs/performance.md).
struct SliceVariant {
  static constexpr std::size_t kCount = 64;
  bool shadows = false;
  bool outlines = false;
  bool mixed_faces = false;      // a drawn pair joins faces of different geometry or size
  bool fan_faces = false;        // a drawn face is a fan
  bool cartesian_faces = false;  // a drawn face is Cartesian
  bool seabed = false;           // a stored scan has a seabed (ScanStoreGL::has_seabed)

  // The variant the drawn hexahedra of `store` need, with or without shadows and outlines.
  static SliceVariant for_drawn(const VisibleSet& visible, const ScanStoreGL& store, bool shaded,
                                bool outlined);
  std::size_t index() const;
  std::vector<std::string> defines() const;
};

// What a frame's slices sample and how they blend.
struct SliceInputs {
  const ScanStoreGL& store;
  const VisibleSet& visible;
  bool back_to_front = false;  // `over`, far to near; else `under`, near to far
  bool overwrite = false;      // Compositing::Overwrite: the depth test keeps the newest
  bool outlined = false;       // membership and stamps into attachment 2
  GLuint empty_vao = 0;
};

// The slice program's frame values but shading's (ShadingPass::add_to_slice_frame adds those).
SliceFrame slice_frame_values(const RenderSettings& settings, const FramePlan& plan,
                              const ScanStoreGL& store, std::uint32_t layers);

class SlicePass {
 public:
  SlicePass();  // builds the floor program: needs a current GL context

  // The accumulation target at the frame's size.
  void ensure(std::uint32_t width, std::uint32_t height);
  // Binds the accumulation target, cleared, for a frame of the settings' size.
  void begin_accumulation(const RenderSettings& settings);
  // Which targets the slices write into `fbo` (this pass's or shading's): colour always, the
  // step's opacity when shaded, the outlines' `membership` (0: none) as attachment 2.
  void select_targets(GLuint fbo, bool shaded, GLuint membership);
  void upload_work_list(const std::vector<std::array<std::uint32_t, 2>>& work);
  // The variant's program (built on first use) in use, with `frame` uploaded; returns it.
  GLuint use_program(const SliceVariant& variant, const SliceFrame& frame);
  // Binds what the slices sample and sets their blending and depth test.
  void bind_state(const SliceInputs& inputs) const;
  // An unshaded frame's slices: `items` work-list entries in one draw call.
  void draw(const SliceInputs& inputs, const SliceVariant& variant, const SliceFrame& frame,
            std::size_t items);
  // Benchmark floor: `planes` screen-aligned quads of NDC half extent `half_extent`, one
  // texture tap per fragment, blended like the slices, into the accumulation target, cleared.
  void draw_floor(const RenderSettings& settings, float half_extent, std::uint32_t planes,
                  const ScanStoreGL& store, GLuint empty_vao);

  GLuint framebuffer() const { return accumulation_fbo_.get(); }
  GLuint accumulation() const { return accumulation_.get(); }
  GLuint depth() const { return depth_.get(); }
  std::uint32_t width() const { return width_; }  // the targets' size (ensure)
  std::uint32_t height() const { return height_; }

 private:
  // floor.vert and floor.frag, and their uniforms' locations.
  struct FloorProgram {
    GLProgram program;
    GLint half_extent = -1;
    GLint plane_count = -1;
    GLint volume = -1;
  };

  std::array<GLProgram, SliceVariant::kCount> programs_;  // by SliceVariant::index()
  FloorProgram floor_;
  GLBuffer work_list_;
  // One upload a frame; orphaned, so that a frame still in flight keeps its values.
  GLBuffer frame_buffer_;
  GLFramebuffer accumulation_fbo_;
  GLTexture accumulation_;  // premultiplied RGBA32F
  GLTexture depth_;
  std::uint32_t width_ = 0;
  std::uint32_t height_ = 0;
};

}  // namespace echoslice::render::detail
