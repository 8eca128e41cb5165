#pragma once
// Pairing of stored scans into the hexahedra's end faces (Paper D, D.4.2, Fig. 4): scans in
// time order, every k-th one (scan skipping), the chain always closed on the newest scan.
// Skipped scans stay in the texture and are reached by interpolating r across them, which
// is only valid while the layers between a pair's two scans are consecutive and alike; so a
// pair never spans the store's wrap from layer n − 1 to layer 0 (it ends there and takes
// the parity layer n instead), nor a change of geometry or image size.

#include <cstdint>
#include <vector>

#include "echoslice/reconstruction/scan_store.hpp"

namespace echoslice::reconstruction {

struct ScanPair {
  std::uint32_t older_layer = 0;
  std::uint32_t newer_layer = 0;
  // Texture layer coordinates of the two faces, in layers: r_newer − r_older is the number of
  // layers the pair spans (1 without skipping); r_newer may be n, the parity layer.
  std::uint32_t older_r = 0;
  std::uint32_t newer_r = 0;
};

// The pairs of the store's live scans, oldest first. `skip` k ≥ 1.
std::vector<ScanPair> pair_scans(const ScanStore& store, std::uint32_t skip);

// Error-bounded skipping (Paper D, Fig. 5): each pair spans as many scans as it can (at most
// `max_skip`) while every skipped scan's proxy corners lie within `tolerance_m` of where the
// pair's interpolation puts them — along a straight track at steady speed that is many
// scans, in a turn or where the vessel pitches, few. The same breaks apply as with a fixed k.
std::vector<ScanPair> pair_scans_within(const ScanStore& store, double tolerance_m,
                                        std::uint32_t max_skip = 32);

// The largest distance between a skipped scan's proxy corners and their interpolation
// between the pair's two scans (0 for a pair of neighbours).
double skipping_error_m(const ScanStore& store, const std::vector<std::uint32_t>& layers_in_order);

}  // namespace echoslice::reconstruction
