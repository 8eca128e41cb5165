#include "echoslice/reconstruction/scan_pairing.hpp"

#include <algorithm>
#include <array>

#include <glm/geometric.hpp>
#include <glm/vec4.hpp>

#include "echoslice/io/core/assert.hpp"
#include "echoslice/io/core/scan_bounds.hpp"

namespace echoslice::reconstruction {

namespace {

bool alike(const StoredScan& a, const StoredScan& b) {
  return a.width == b.width && a.height == b.height && a.geometry == b.geometry;
}

std::array<glm::dvec3, 4> proxy_corners(const StoredScan& scan) {
  const io::Aabb box =
      io::geometry_bounds(scan.geometry, scan.width, scan.height, scan.valid, glm::dmat4(1.0));
  std::array<glm::dvec3, 4> corners;
  for (int c = 0; c < 4; ++c) {
    const glm::dvec2 p((c & 1) ? box.max.x : box.min.x, (c & 2) ? box.max.y : box.min.y);
    corners[c] = glm::dvec3(scan.pose * glm::dvec4(p, 0.0, 1.0));
  }
  return corners;
}

}  // namespace

double skipping_error_m(const ScanStore& store, const std::vector<std::uint32_t>& layers) {
  if (layers.size() < 3) return 0.0;
  const auto first = proxy_corners(store.layer(layers.front()));
  const auto last = proxy_corners(store.layer(layers.back()));
  const double span = static_cast<double>(layers.size() - 1);
  double worst = 0.0;
  for (std::size_t m = 1; m + 1 < layers.size(); ++m) {
    // r-interpolation places skipped scan m at w = m / span between the faces.
    const double w = static_cast<double>(m) / span;
    const auto corners = proxy_corners(store.layer(layers[m]));
    for (int c = 0; c < 4; ++c) {
      worst = std::max(worst, glm::distance(corners[c], first[c] + w * (last[c] - first[c])));
    }
  }
  return worst;
}

namespace {

// Pairs the live scans, extending each pair while `may_extend(current, next)` allows.
template <class MayExtend>
std::vector<ScanPair> pair_with(const ScanStore& store, MayExtend&& may_extend) {
  const std::vector<std::uint32_t> live = store.live_layers();
  std::vector<ScanPair> pairs;
  if (live.size() < 2) return pairs;
  const std::uint32_t n = store.capacity();
  const std::size_t last = live.size() - 1;

  // Whether the transition from live scan i to i + 1 may only be a pair of its own: across
  // the wrap (the parity layer stands in for layer 0) or across a change of geometry.
  auto breaking = [&](std::size_t i) {
    return live[i] == n - 1 || !alike(store.layer(live[i]), store.layer(live[i + 1]));
  };

  std::size_t current = 0;
  while (current < last) {
    std::size_t next = current + 1;
    if (!breaking(current)) {
      while (next < last && !breaking(next) && may_extend(live, current, next + 1)) ++next;
    }
    const std::uint32_t older = live[current];
    const auto span = static_cast<std::uint32_t>(next - current);
    pairs.push_back({older, live[next], older, older + span});
    ECHOSLICE_ASSERT(older + span == live[next] || (live[next] == 0 && older + span == n),
                     "a pair spans consecutive layers or ends on the parity layer");
    current = next;
  }
  return pairs;
}

}  // namespace

std::vector<ScanPair> pair_scans(const ScanStore& store, std::uint32_t skip) {
  ECHOSLICE_ASSERT(skip >= 1, "scan skipping k is at least 1");
  return pair_with(store, [&](const std::vector<std::uint32_t>&, std::size_t current,
                              std::size_t candidate) { return candidate - current <= skip; });
}

std::vector<ScanPair> pair_scans_within(const ScanStore& store, double tolerance_m,
                                        std::uint32_t max_skip) {
  ECHOSLICE_ASSERT(max_skip >= 1 && tolerance_m >= 0.0, "a positive span and tolerance");
  return pair_with(store, [&](const std::vector<std::uint32_t>& live, std::size_t current,
                              std::size_t candidate) {
    if (candidate - current > max_skip) return false;
    const std::vector<std::uint32_t> span(
        live.begin() + static_cast<std::ptrdiff_t>(current),
        live.begin() + static_cast<std::ptrdiff_t>(candidate) + 1);
    return skipping_error_m(store, span) <= tolerance_m;
  });
}

}  // namespace echoslice::reconstruction
