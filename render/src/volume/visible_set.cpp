#include "volume/visible_set.hpp"

#include <algorithm>
#include <variant>

#include "echoslice/reconstruction/scan_pairing.hpp"

namespace echoslice::render::detail {

namespace {

// std430 image of the shaders' `Hexahedron` (common.glsl).
struct HexahedronRecord {
  std::array<std::array<float, 4>, 8> corner;
  std::array<std::array<float, 4>, 4> plane;
  std::array<std::int32_t, 4> info;
  std::array<float, 4> tile;
  std::array<float, 4> ages;
};
static_assert(sizeof(HexahedronRecord) == 15 * 16);

bool alike(const reconstruction::StoredScan& a, const reconstruction::StoredScan& b) {
  return a.width == b.width && a.height == b.height && a.geometry == b.geometry &&
         a.valid == b.valid;
}

bool same_points(const std::vector<TransferPoint>& a, const std::vector<TransferPoint>& b) {
  return std::equal(a.begin(), a.end(), b.begin(), b.end(),
                    [](const TransferPoint& p, const TransferPoint& q) {
                      return p.intensity == q.intensity && p.rgba == q.rgba;
                    });
}

}  // namespace

VisibleSet::VisibleSet() {
  glTextureStorage1D(transfer.get(), 1, GL_RGBA32F, kTransferTableSize);
  glTextureParameteri(transfer.get(), GL_TEXTURE_MIN_FILTER, GL_LINEAR);
  glTextureParameteri(transfer.get(), GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  glTextureParameteri(transfer.get(), GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
}

void VisibleSet::rebuild(const reconstruction::ScanStore& store, std::uint32_t skip,
                         std::optional<double> tolerance) {
  if (built_generation == store.generation() && built_skip == skip &&
      built_tolerance == tolerance) {
    return;
  }
  const auto pairs =
      tolerance ? reconstruction::pair_scans_within(store, *tolerance, skip == 1 ? 32 : skip)
                : reconstruction::pair_scans(store, skip);
  auto build = reconstruction::build_hexahedra(store, pairs);
  built = std::move(build.hexahedra);
  built_unsplit = build.unsplit_intersections;
  built_prisms = static_cast<std::uint32_t>(
      std::count_if(built.begin(), built.end(), [](const auto& h) { return h.prism; }));
  bounds = io::Aabb{};
  for (std::uint32_t layer : store.live_layers()) {
    const auto& scan = store.layer(layer);
    bounds.extend(
        io::geometry_bounds(scan.geometry, scan.width, scan.height, scan.valid, scan.pose));
  }
  origin = bounds.empty() ? glm::dvec3(0.0) : 0.5 * (bounds.min + bounds.max);
  built_generation = store.generation();
  built_skip = skip;
  built_tolerance = tolerance;
  cull_valid = false;
}

void VisibleSet::upload(const reconstruction::ScanStore& store,
                        const TransferFunction& transfer_function, bool cull,
                        std::optional<double> outline_threshold) {
  // Tabulated and uploaded only when the function changes, not every frame.
  const bool table_changed = !table_points ||
                             table_spacing != transfer_function.reference_spacing_m() ||
                             !same_points(*table_points, transfer_function.points());
  if (table_changed) {
    table_points = transfer_function.points();
    table_spacing = transfer_function.reference_spacing_m();
    table = transfer_function.tabulate(kTransferTableSize);
    glTextureSubImage1D(transfer.get(), 0, 0, kTransferTableSize, GL_RGBA, GL_FLOAT, table.data());
  }
  if (cull_valid && !table_changed && cull == culled && outline_threshold == culled_threshold) {
    return;
  }
  culled = cull;
  culled_threshold = outline_threshold;
  const double newest_time = store.empty() ? 0.0 : store.newest().timestamp_s;
  // Newest first, so that within a plane newer polygons are drawn first (front).
  std::vector<HexahedronRecord> records;
  records.reserve(built.size());
  visible_corners.clear();
  transparent = 0;
  drawn_mixed_faces = 0;
  drawn_fan_faces = false;
  drawn_cartesian_faces = false;
  for (auto it = built.rbegin(); it != built.rend(); ++it) {
    const reconstruction::Hexahedron& h = *it;
    if (cull && transfer_function.transparent_over(h.min_intensity, h.max_intensity) &&
        !(outline_threshold && h.max_intensity >= *outline_threshold)) {
      ++transparent;
      continue;
    }
    HexahedronRecord record{};
    std::array<glm::dvec3, 8> corners;
    for (int i = 0; i < 8; ++i) {
      const glm::dvec3 p = reconstruction::vertex(h, i).world - origin;
      corners[i] = p;
      record.corner[i] = {static_cast<float>(p.x), static_cast<float>(p.y), static_cast<float>(p.z),
                          1.0f};
    }
    for (int i = 0; i < 4; ++i) {
      record.plane[i] = {
          static_cast<float>(h.older[i].plane.x), static_cast<float>(h.older[i].plane.y),
          static_cast<float>(h.newer[i].plane.x), static_cast<float>(h.newer[i].plane.y)};
    }
    const bool same = alike(store.layer(h.pair.older_layer), store.layer(h.pair.newer_layer));
    record.info = {static_cast<std::int32_t>(h.pair.older_r),
                   static_cast<std::int32_t>(h.pair.newer_r), same ? 1 : 0, 0};
    if (!same) ++drawn_mixed_faces;
    for (std::uint32_t layer : {h.pair.older_layer, h.pair.newer_layer}) {
      const bool fan = std::holds_alternative<io::FanGeometry>(store.layer(layer).geometry);
      drawn_fan_faces = drawn_fan_faces || fan;
      drawn_cartesian_faces = drawn_cartesian_faces || !fan;
    }
    // Open at the valid extent's far edges, which the valid test already closes.
    const io::PixelRect& valid = store.layer(h.pair.older_layer).valid;
    const io::PixelRect& t = h.older_tile;
    const bool last_u = t.x + t.width >= valid.x + valid.width;
    const bool last_v = t.y + t.height >= valid.y + valid.height;
    record.tile = {static_cast<float>(t.x), static_cast<float>(t.y),
                   last_u ? 1e30f : static_cast<float>(t.x + t.width),
                   last_v ? 1e30f : static_cast<float>(t.y + t.height)};
    record.ages = {static_cast<float>(newest_time - store.layer(h.pair.older_layer).timestamp_s),
                   static_cast<float>(newest_time - store.layer(h.pair.newer_layer).timestamp_s),
                   0.0f, 0.0f};
    records.push_back(record);
    visible_corners.push_back(corners);
  }
  if (!hexahedra) hexahedra = create_buffer();
  glNamedBufferData(
      hexahedra.get(),
      static_cast<GLsizeiptr>(std::max<std::size_t>(records.size(), 1) * sizeof(HexahedronRecord)),
      records.empty() ? nullptr : records.data(), GL_STATIC_DRAW);
  drawn = static_cast<GLsizei>(records.size());
  cull_valid = true;
}

}  // namespace echoslice::render::detail
