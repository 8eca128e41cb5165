#pragma once
// Hexahedra joining the two scans of a pair (Paper D, D.4.1, Fig. 3). Each end face is the
// scan's proxy rectangle in its image plane (the valid extent of a Cartesian image, the
// bounding rectangle of a fan's sector); corners correspond, so the side faces are generally
// not planar. Where the two scans intersect (a turn tighter than the scan is wide), the
// hexahedron is split along the intersection line into two prisms: hexahedra whose face on
// the line is collapsed. With the store's tile grid g > 1, each pair gives g × g hexahedra,
// one per tile, so that transparent tiles can be left out.

#include <array>
#include <cstdint>
#include <vector>

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include "echoslice/reconstruction/scan_pairing.hpp"
#include "echoslice/reconstruction/scan_store.hpp"

namespace echoslice::reconstruction {

struct HexahedronCorner {
  glm::dvec3 world;  // metres
  glm::dvec2 plane;  // the face's own image-plane coordinates, metres
};

struct Hexahedron {
  // Faces in corresponding corner order: older[i] is joined to newer[i] by edge i.
  std::array<HexahedronCorner, 4> older;
  std::array<HexahedronCorner, 4> newer;
  ScanPair pair;
  bool prism = false;  // one half of a split pair
  // The tile of each face's pixels this hexahedron stands for (the whole valid extent with
  // a tile grid of 1). A point belongs to the hexahedron only where its older-face pixel
  // lies in older_tile: the tiles' proxy rectangles overlap where a fan's do, the tiles not.
  io::PixelRect older_tile;
  io::PixelRect newer_tile;
  std::uint32_t tile_index = 0;  // j·grid + i
  // Intensity range of the tile over the pair's layers (skipped ones included), for
  // transfer-function culling.
  float min_intensity = 0.0f;
  float max_intensity = 0.0f;
};

struct HexahedraBuild {
  std::vector<Hexahedron> hexahedra;  // in pair order (oldest first)
  // Pairs whose scans intersect along a line that does not cut two opposite edges of both
  // rectangles (a corner clipped): kept whole, so their reconstruction is approximate there.
  std::uint32_t unsplit_intersections = 0;
};

// The plane-space rectangle (min, max) standing in for a stored scan's pixels `rect`
// (default: its valid extent).
std::array<glm::dvec2, 2> proxy_rectangle(const StoredScan& scan);
std::array<glm::dvec2, 2> proxy_rectangle(const StoredScan& scan, const io::PixelRect& rect);

HexahedraBuild build_hexahedra(const ScanStore& store, const std::vector<ScanPair>& pairs);

// Corner i of a hexahedron as one of 8 vertices: 0–3 the older face, 4–7 the newer face.
const HexahedronCorner& vertex(const Hexahedron& hexahedron, int index);

}  // namespace echoslice::reconstruction
