#include "volume/slice_frame.hpp"

#include <array>
#include <utility>

#include "echoslice/io/core/assert.hpp"

namespace echoslice::render::detail {

void check_slice_frame_layout(GLuint program) {
  const GLuint block = glGetUniformBlockIndex(program, "SliceFrame");
  ECHOSLICE_ASSERT(block != GL_INVALID_INDEX, "the slice program has its SliceFrame block");
  GLint size = 0;
  glGetActiveUniformBlockiv(program, block, GL_UNIFORM_BLOCK_DATA_SIZE, &size);
  ECHOSLICE_ASSERT(size > 0 && static_cast<std::size_t>(size) <= sizeof(SliceFrame) &&
                       static_cast<std::size_t>(size) > sizeof(SliceFrame) - 16,
                   "SliceFrame's size in the shaders and in slice_frame.hpp agree");
  const std::array<std::pair<const char*, std::size_t>, 23> members = {{
      {"u_view_projection", offsetof(SliceFrame, view_projection)},
      {"u_view", offsetof(SliceFrame, view)},
      {"u_texture_size", offsetof(SliceFrame, texture_size)},
      {"u_first_depth", offsetof(SliceFrame, first_depth)},
      {"u_viewport", offsetof(SliceFrame, viewport)},
      {"u_tan_half_fov", offsetof(SliceFrame, tan_half_fov)},
      {"u_spacing", offsetof(SliceFrame, spacing)},
      {"u_plane_count", offsetof(SliceFrame, plane_count)},
      {"u_back_to_front", offsetof(SliceFrame, back_to_front)},
      {"u_layers", offsetof(SliceFrame, layers)},
      {"u_spacing_ratio", offsetof(SliceFrame, spacing_ratio)},
      {"u_perspective", offsetof(SliceFrame, perspective)},
      {"u_overwrite", offsetof(SliceFrame, overwrite)},
      {"u_threshold", offsetof(SliceFrame, threshold)},
      {"u_outline_window", offsetof(SliceFrame, outline_window)},
      {"u_focal_px", offsetof(SliceFrame, focal_px)},
      {"u_frame_centre", offsetof(SliceFrame, frame_centre)},
      {"u_drift", offsetof(SliceFrame, drift)},
      {"u_grid_origin", offsetof(SliceFrame, grid_origin)},
      {"u_grid_size", offsetof(SliceFrame, grid_size)},
      {"u_traversal_sign", offsetof(SliceFrame, traversal_sign)},
      {"u_reference_s", offsetof(SliceFrame, reference_s)},
      {"u_grid_texel", offsetof(SliceFrame, grid_texel)},
  }};
  for (const auto& [name, offset] : members) {
    GLuint index = GL_INVALID_INDEX;
    glGetUniformIndices(program, 1, &name, &index);
    ECHOSLICE_ASSERT(index != GL_INVALID_INDEX, "every SliceFrame member is in the block");
    GLint gl_offset = -1;
    glGetActiveUniformsiv(program, 1, &index, GL_UNIFORM_OFFSET, &gl_offset);
    ECHOSLICE_ASSERT(gl_offset >= 0 && static_cast<std::size_t>(gl_offset) == offset,
                     "a SliceFrame member's offset in the shaders and in slice_frame.hpp agree");
  }
}

}  // namespace echoslice::render::detail
