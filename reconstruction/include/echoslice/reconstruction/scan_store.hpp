#pragma once
// Bookkeeping of the scan store (Paper D, D.4.2): scans live in the n layers of one 3D
// texture like cards in an index box, plus a parity layer n that duplicates layer 0 so the
// pair (layer n − 1, layer 0) stays adjacent in r. When the store is full a new scan takes
// the layer of the oldest one; the entry position E is that oldest scan's layer. This class
// decides which layers change; ScanStoreGL (render/) moves the pixels.

#include <array>
#include <cstdint>
#include <optional>
#include <vector>

#include <glm/mat4x4.hpp>

#include "echoslice/io/core/scan.hpp"
#include "echoslice/reconstruction/intensity_summary.hpp"
#include "echoslice/reconstruction/near_field.hpp"
#include "echoslice/reconstruction/seabed.hpp"

namespace echoslice::reconstruction {

// What the store keeps of a scan beside its pixels.
struct StoredScan {
  std::uint64_t sequence = 0;
  double timestamp_s = 0.0;
  glm::dmat4 pose{1.0};
  io::ScanGeometry geometry;
  std::uint32_t width = 0;  // the scan's own extent within the layer (sizes may change)
  std::uint32_t height = 0;
  io::PixelRect valid;
  // Intensity range over the valid extent, for skipping hexahedra that are transparent
  // under the current transfer function.
  float min_intensity = 0.0f;
  float max_intensity = 0.0f;
  // The valid extent cut into tile_grid × tile_grid tiles (row-major, tile (i, j) at
  // j·grid + i), each with the intensity range of its pixels and their neighbours (bilinear
  // filtering reaches half a pixel beyond a tile).
  std::uint32_t tile_grid = 1;
  std::vector<std::array<float, 2>> tile_ranges;
  io::PixelRect tile(std::uint32_t i, std::uint32_t j) const;
  // What the stream said it is, and its histogram and coverage, for the defaults.
  io::ScanMetadata metadata = {};
  IntensitySummary intensities = {};
  // Per column, the row coordinate where the seabed begins and that of the bottom (seabed.hpp);
  // empty for scans without a seabed (ultrasound, or with the rule off).
  std::vector<float> seabed_rows;
  std::vector<float> bottom_rows;
  bool bottom_from_sounder = false;
};

// A layer whose texture contents must be replaced: `layer` receives the new scan (and so
// does the parity layer when `layer` is 0).
struct LayerUpload {
  std::uint32_t layer = 0;
  bool also_parity_layer = false;
};

// After a capacity change the texture is rebuilt: new layer `to` takes old layer `from`.
struct LayerMove {
  std::uint32_t from = 0;
  std::uint32_t to = 0;
};

class ScanStore {
 public:
  // `capacity` n ≥ 1 scans. Scans older than `time_to_live_s` behind the newest scan leave
  // the rendered set even while the store is not full (none: they stay until overwritten).
  // `tile_grid` g: each scan's valid extent is cut into g × g tiles whose hexahedra are
  // culled one by one where the transfer function makes them transparent. `near_field`: the
  // rows next to the transducer left out of each scan's valid extent (near_field.hpp).
  // `seabed`: which scans' rows at and below the sea bottom are marked (seabed.hpp).
  explicit ScanStore(std::uint32_t capacity, std::optional<double> time_to_live_s = std::nullopt,
                     std::uint32_t tile_grid = 1, NearField near_field = {}, Seabed seabed = {});

  // Stores a validated scan whose timestamp is later than the newest stored one; a scan that
  // starts a survey (io::Scan::starts_survey) first empties the store.
  LayerUpload insert(const io::Scan& scan);

  std::uint32_t capacity() const { return capacity_; }
  std::uint32_t layer_count() const { return capacity_ + 1; }  // with the parity layer
  std::uint32_t tile_grid() const { return tile_grid_; }
  const NearFieldCut& near_field() const { return near_field_; }
  const Seabed& seabed() const { return seabed_; }
  std::uint32_t size() const { return size_; }
  bool empty() const { return size_ == 0; }
  // E: the layer of the oldest stored scan.
  std::uint32_t entry_position() const { return entry_; }
  const StoredScan& layer(std::uint32_t index) const;
  const StoredScan& newest() const;

  // Layers of the scans in the rendered set, oldest first: every stored scan whose timestamp
  // is within the time-to-live of the newest one. The clock is the scans' own, so replay at
  // any speed ages scans as live acquisition does.
  std::vector<std::uint32_t> live_layers() const;

  // Changes n at run time, keeping the newest min(size, capacity) scans, compacted into
  // layers 0.. in time order (E becomes 0). Returns the moves for the texture.
  std::vector<LayerMove> set_capacity(std::uint32_t capacity);
  void set_time_to_live(std::optional<double> time_to_live_s);
  std::optional<double> time_to_live_s() const { return time_to_live_s_; }

  // Changes whenever the rendered set may have changed (insert, capacity, time-to-live):
  // hexahedra are rebuilt when it differs from the one they were built for, never per frame.
  std::uint64_t generation() const { return generation_; }

 private:
  std::uint32_t capacity_;
  std::uint32_t tile_grid_;
  NearFieldCut near_field_;
  Seabed seabed_;
  std::uint32_t size_ = 0;
  std::uint32_t entry_ = 0;
  std::optional<double> time_to_live_s_;
  std::vector<StoredScan> layers_;  // capacity_ entries; the parity layer mirrors layer 0
  std::uint64_t generation_ = 0;
};

}  // namespace echoslice::reconstruction
