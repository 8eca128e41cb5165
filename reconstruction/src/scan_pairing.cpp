#include "echoslice/reconstruction/scan_pairing.hpp"

#include "echoslice/io/assert.hpp"

namespace echoslice::reconstruction {

namespace {

bool alike(const StoredScan& a, const StoredScan& b) {
  return a.width == b.width && a.height == b.height && a.geometry == b.geometry;
}

}  // namespace

std::vector<ScanPair> pair_scans(const ScanStore& store, std::uint32_t skip) {
  ECHOSLICE_ASSERT(skip >= 1, "scan skipping k is at least 1");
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
      while (next < last && next - current < skip && !breaking(next)) ++next;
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

}  // namespace echoslice::reconstruction
