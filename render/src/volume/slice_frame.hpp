#pragma once
// The slice program's per-frame values as its std140 block SliceFrame (common.glsl) lays
// them out, written with one buffer upload a frame instead of a uniform call each. The
// offsets are asserted here against the std140 rules and, when a slice program is built,
// against what the GL reports (check_slice_frame_layout).

#include <cstddef>
#include <cstdint>

#include <glm/mat4x4.hpp>
#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include "gl/gl_objects.hpp"

namespace echoslice::render::detail {

struct SliceFrame {
  glm::mat4 view_projection{1.0f};
  glm::mat4 view{1.0f};
  glm::vec3 texture_size{0.0f};
  float first_depth = 0.0f;
  glm::vec2 viewport{0.0f};
  glm::vec2 tan_half_fov{0.0f};
  float spacing = 0.0f;
  std::int32_t plane_count = 0;
  std::uint32_t back_to_front = 0;  // GLSL bool: 4 bytes
  std::int32_t layers = 0;
  float spacing_ratio = 0.0f;
  std::uint32_t perspective = 0;
  std::uint32_t overwrite = 0;
  float threshold = 0.0f;
  float outline_window = 0.0f;
  float focal_px = 0.0f;
  glm::vec2 frame_centre{0.0f};
  glm::vec2 drift{0.0f};
  glm::vec2 grid_origin{0.0f};
  glm::vec2 grid_size{0.0f};
  float traversal_sign = 1.0f;
  float reference_s = 0.0f;
  float grid_texel = 0.0f;
  std::int32_t seabed_style = 0;
  float padding[2] = {};  // a std140 block's size is a multiple of 16
};

// std140: mat4 columns and vec3 at 16-byte boundaries, vec2 at 8, scalars at 4.
static_assert(offsetof(SliceFrame, view) == 64);
static_assert(offsetof(SliceFrame, texture_size) == 128);
static_assert(offsetof(SliceFrame, first_depth) == 140);
static_assert(offsetof(SliceFrame, viewport) == 144);
static_assert(offsetof(SliceFrame, tan_half_fov) == 152);
static_assert(offsetof(SliceFrame, spacing) == 160);
static_assert(offsetof(SliceFrame, layers) == 172);
static_assert(offsetof(SliceFrame, threshold) == 188);
static_assert(offsetof(SliceFrame, frame_centre) == 200);
static_assert(offsetof(SliceFrame, grid_size) == 224);
static_assert(offsetof(SliceFrame, grid_texel) == 240);
static_assert(offsetof(SliceFrame, seabed_style) == 244);
static_assert(sizeof(SliceFrame) == 256);

// Asserts that `program`'s SliceFrame block has this struct's size and offsets (a shader and
// this header edited apart is a programming error).
void check_slice_frame_layout(GLuint program);

}  // namespace echoslice::render::detail
