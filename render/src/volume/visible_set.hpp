#pragma once
// The hexahedra a frame draws (Paper D, D.4), with what the slice pass samples them through:
// built from the store's scan pairs (again only when the stored set or the skipping
// changes), culled where the transfer function makes them transparent (again only when the
// function or the hexahedra change), uploaded newest first, and the function's table. Owns
// the hexahedra buffer and the transfer table. Render-thread only.

#include <array>
#include <cstdint>
#include <optional>
#include <vector>

#include <glm/vec3.hpp>

#include "echoslice/io/core/scan_bounds.hpp"
#include "echoslice/reconstruction/hexahedron.hpp"
#include "echoslice/reconstruction/scan_store.hpp"
#include "echoslice/render/core/transfer_function.hpp"
#include "gl/gl_objects.hpp"

namespace echoslice::render::detail {

struct VisibleSet {
  VisibleSet();  // needs a current GL context

  void rebuild(const reconstruction::ScanStore& store, std::uint32_t skip,
               std::optional<double> tolerance);
  // Culling transparent hexahedra is exact only when blending (`cull`): with overwrite a
  // clear newer hexahedron must still hide older ones. With outlines, hexahedra reaching the
  // outline threshold are drawn even where clear.
  void upload(const reconstruction::ScanStore& store, const TransferFunction& transfer_function,
              bool cull, std::optional<double> outline_threshold);

  // Hexahedra, rebuilt only when the stored set or the skipping changes.
  GLBuffer hexahedra;
  std::vector<reconstruction::Hexahedron> built;
  std::uint64_t built_generation = ~0ull;
  std::uint32_t built_skip = 0;
  std::optional<double> built_tolerance;
  std::uint32_t built_prisms = 0;
  std::uint32_t built_unsplit = 0;
  io::Aabb bounds;
  glm::dvec3 origin{0.0};  // frame origin: float positions stay precise far from (0, 0, 0)

  // Transfer-function culling, redone when the function or the hexahedra change.
  std::vector<float> table;
  std::optional<std::vector<TransferPoint>> table_points;
  double table_spacing = 0.0;
  GLTexture transfer = create_texture(GL_TEXTURE_1D);
  GLsizei drawn = 0;
  // What the drawn hexahedra need of the slice shaders: two-face sampling for pairs of
  // different faces (their count is a frame statistic), and which pixel mappings occur.
  std::uint32_t drawn_mixed_faces = 0;
  bool drawn_fan_faces = false;
  bool drawn_cartesian_faces = false;
  std::uint32_t transparent = 0;
  bool cull_valid = false;
  bool culled = false;
  std::optional<double> culled_threshold;

  // Eye-space corners of the visible hexahedra are not kept; their world corners are, to
  // bucket them by plane each frame.
  std::vector<std::array<glm::dvec3, 8>> visible_corners;
};

}  // namespace echoslice::render::detail
