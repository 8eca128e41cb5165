#include "echoslice/reconstruction/hexahedron.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include <glm/geometric.hpp>
#include <glm/vec4.hpp>

#include "echoslice/io/core/assert.hpp"
#include "echoslice/io/core/scan_bounds.hpp"

namespace echoslice::reconstruction {

namespace {

std::array<HexahedronCorner, 4> face_of(const StoredScan& scan, const io::PixelRect& tile) {
  const auto rect = proxy_rectangle(scan, tile);
  const std::array<glm::dvec2, 4> plane{
      glm::dvec2(rect[0].x, rect[0].y), glm::dvec2(rect[1].x, rect[0].y),
      glm::dvec2(rect[1].x, rect[1].y), glm::dvec2(rect[0].x, rect[1].y)};
  std::array<HexahedronCorner, 4> face;
  for (int i = 0; i < 4; ++i) {
    face[i] = {glm::dvec3(scan.pose * glm::dvec4(plane[i], 0.0, 1.0)), plane[i]};
  }
  return face;
}

struct Plane {
  glm::dvec3 normal;
  double offset;  // normal · x = offset
  double distance(const glm::dvec3& p) const { return glm::dot(normal, p) - offset; }
};

Plane plane_of(const StoredScan& scan) {
  const glm::dvec3 normal =
      glm::normalize(glm::cross(glm::dvec3(scan.pose[0]), glm::dvec3(scan.pose[1])));
  return {normal, glm::dot(normal, glm::dvec3(scan.pose[3]))};
}

// Where the other scan's plane cuts edge (i, i+1) of the face, if it does strictly.
std::optional<HexahedronCorner> cut_edge(const std::array<HexahedronCorner, 4>& face, int i,
                                         const Plane& plane) {
  const HexahedronCorner& a = face[i];
  const HexahedronCorner& b = face[(i + 1) % 4];
  const double da = plane.distance(a.world);
  const double db = plane.distance(b.world);
  if (!((da < 0.0 && db > 0.0) || (da > 0.0 && db < 0.0))) return std::nullopt;
  const double t = da / (da - db);
  return HexahedronCorner{a.world + t * (b.world - a.world), a.plane + t * (b.plane - a.plane)};
}

bool strictly_one_side(const std::array<HexahedronCorner, 4>& face, const Plane& plane) {
  int positive = 0, negative = 0;
  for (const auto& corner : face) {
    const double d = plane.distance(corner.world);
    positive += d > 0.0 ? 1 : 0;
    negative += d < 0.0 ? 1 : 0;
  }
  return positive == 0 || negative == 0;
}

// The interval between two points on the planes' common line, as positions along it.
std::array<double, 2> along(const HexahedronCorner& p, const HexahedronCorner& q,
                            const glm::dvec3& direction) {
  const double a = glm::dot(p.world, direction);
  const double b = glm::dot(q.world, direction);
  return {std::min(a, b), std::max(a, b)};
}

// Adds the pair's hexahedron, or the two prisms it splits into where its faces intersect.
void add_split_or_whole(const Hexahedron& whole, const Plane& plane_a, const Plane& plane_b,
                        HexahedraBuild& build) {
  if (strictly_one_side(whole.newer, plane_a) || strictly_one_side(whole.older, plane_b)) {
    build.hexahedra.push_back(whole);
    return;
  }
  // The faces' planes meet in a line that crosses both rectangles' spans: find where.
  struct Cut {
    int edge;
    HexahedronCorner point;
  };
  auto cuts_of = [](const std::array<HexahedronCorner, 4>& face, const Plane& plane) {
    std::vector<Cut> cuts;
    for (int edge = 0; edge < 4; ++edge) {
      if (auto point = cut_edge(face, edge, plane)) cuts.push_back({edge, *point});
    }
    return cuts;
  };
  const auto cuts_a = cuts_of(whole.older, plane_b);
  const auto cuts_b = cuts_of(whole.newer, plane_a);
  if (cuts_a.size() != 2 || cuts_b.size() != 2) {  // a corner merely touching the plane
    build.hexahedra.push_back(whole);
    return;
  }
  const glm::dvec3 direction = glm::cross(plane_a.normal, plane_b.normal);
  const auto span_a = along(cuts_a[0].point, cuts_a[1].point, direction);
  const auto span_b = along(cuts_b[0].point, cuts_b[1].point, direction);
  if (span_a[1] < span_b[0] || span_b[1] < span_a[0]) {  // the rectangles pass each other
    build.hexahedra.push_back(whole);
    return;
  }
  const int first = cuts_a[0].edge;
  const int second = cuts_a[1].edge;
  if (second != first + 2 || cuts_b[0].edge != first || cuts_b[1].edge != second) {
    build.hexahedra.push_back(whole);
    ++build.unsplit_intersections;
    return;
  }
  // Corners first+1 .. second lie on one side of the line, second+1 .. first on the other;
  // each prism keeps its side of both faces, and its face on the line is collapsed.
  const HexahedronCorner& a1 = cuts_a[0].point;
  const HexahedronCorner& a2 = cuts_a[1].point;
  const HexahedronCorner& b1 = cuts_b[0].point;
  const HexahedronCorner& b2 = cuts_b[1].point;
  const int f1 = first + 1;
  const int s1 = (second + 1) % 4;
  Hexahedron near = whole;
  Hexahedron far = whole;
  near.prism = far.prism = true;
  near.older = {a1, whole.older[f1], whole.older[second], a2};
  near.newer = {b1, whole.newer[f1], whole.newer[second], b2};
  far.older = {a2, whole.older[s1], whole.older[first], a1};
  far.newer = {b2, whole.newer[s1], whole.newer[first], b1};
  build.hexahedra.push_back(near);
  build.hexahedra.push_back(far);
}

}  // namespace

std::array<glm::dvec2, 2> proxy_rectangle(const StoredScan& scan) {
  return proxy_rectangle(scan, scan.valid);
}

std::array<glm::dvec2, 2> proxy_rectangle(const StoredScan& scan, const io::PixelRect& rect) {
  const io::Aabb box =
      io::geometry_bounds(scan.geometry, scan.width, scan.height, rect, glm::dmat4(1.0));
  return {glm::dvec2(box.min), glm::dvec2(box.max)};
}

const HexahedronCorner& vertex(const Hexahedron& hexahedron, int index) {
  ECHOSLICE_ASSERT(index >= 0 && index < 8, "a hexahedron has 8 vertices");
  return index < 4 ? hexahedron.older[index] : hexahedron.newer[index - 4];
}

HexahedraBuild build_hexahedra(const ScanStore& store, const std::vector<ScanPair>& pairs) {
  HexahedraBuild build;
  build.hexahedra.reserve(pairs.size());
  const std::uint32_t grid = store.tile_grid();
  const std::uint32_t n = store.capacity();
  for (const ScanPair& pair : pairs) {
    const StoredScan& a = store.layer(pair.older_layer);
    const StoredScan& b = store.layer(pair.newer_layer);
    const Plane plane_a = plane_of(a);
    const Plane plane_b = plane_of(b);
    for (std::uint32_t tile = 0; tile < grid * grid; ++tile) {
      const std::uint32_t ti = tile % grid;
      const std::uint32_t tj = tile / grid;
      Hexahedron whole;
      whole.older_tile = a.tile(ti, tj);
      whole.newer_tile = b.tile(ti, tj);
      if (whole.older_tile.width == 0 || whole.older_tile.height == 0 ||
          whole.newer_tile.width == 0 || whole.newer_tile.height == 0) {
        continue;  // fewer pixels than tiles
      }
      whole.tile_index = tile;
      whole.older = face_of(a, whole.older_tile);
      whole.newer = face_of(b, whole.newer_tile);
      whole.pair = pair;
      whole.min_intensity = std::numeric_limits<float>::infinity();
      whole.max_intensity = -std::numeric_limits<float>::infinity();
      for (std::uint32_t r = pair.older_r; r <= pair.newer_r; ++r) {
        const auto& range = store.layer(r % n).tile_ranges[tile];
        whole.min_intensity = std::min(whole.min_intensity, range[0]);
        whole.max_intensity = std::max(whole.max_intensity, range[1]);
      }

      add_split_or_whole(whole, plane_a, plane_b, build);
    }
  }
  return build;
}

}  // namespace echoslice::reconstruction
