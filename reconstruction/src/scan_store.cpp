#include "echoslice/reconstruction/scan_store.hpp"

#include <algorithm>
#include <limits>

#include "echoslice/io/assert.hpp"

namespace echoslice::reconstruction {

namespace {

StoredScan describe(const io::Scan& scan, std::uint32_t grid) {
  StoredScan stored;
  stored.sequence = scan.sequence;
  stored.timestamp_s = scan.timestamp_s;
  stored.pose = scan.pose;
  stored.geometry = scan.geometry;
  stored.width = scan.width;
  stored.height = scan.height;
  stored.valid = scan.valid_rect();
  float lo = std::numeric_limits<float>::infinity();
  float hi = -std::numeric_limits<float>::infinity();
  for (std::uint32_t v = stored.valid.y; v < stored.valid.y + stored.valid.height; ++v) {
    for (std::uint32_t u = stored.valid.x; u < stored.valid.x + stored.valid.width; ++u) {
      const float value = scan.intensity(u, v);
      lo = std::min(lo, value);
      hi = std::max(hi, value);
    }
  }
  stored.min_intensity = lo;
  stored.max_intensity = hi;
  stored.tile_grid = grid;
  stored.tile_ranges.resize(std::size_t{grid} * grid);
  const io::PixelRect& valid = stored.valid;
  for (std::uint32_t j = 0; j < grid; ++j) {
    for (std::uint32_t i = 0; i < grid; ++i) {
      const io::PixelRect t = stored.tile(i, j);
      float tile_lo = std::numeric_limits<float>::infinity();
      float tile_hi = -std::numeric_limits<float>::infinity();
      // One pixel around the tile too, clamped to the valid extent.
      const std::uint32_t u0 = t.x > valid.x ? t.x - 1 : t.x;
      const std::uint32_t v0 = t.y > valid.y ? t.y - 1 : t.y;
      const std::uint32_t u1 = std::min(t.x + t.width + 1, valid.x + valid.width);
      const std::uint32_t v1 = std::min(t.y + t.height + 1, valid.y + valid.height);
      for (std::uint32_t v = v0; v < v1; ++v) {
        for (std::uint32_t u = u0; u < u1; ++u) {
          const float value = scan.intensity(u, v);
          tile_lo = std::min(tile_lo, value);
          tile_hi = std::max(tile_hi, value);
        }
      }
      stored.tile_ranges[std::size_t{j} * grid + i] = {tile_lo, tile_hi};
    }
  }
  return stored;
}

}  // namespace

io::PixelRect StoredScan::tile(std::uint32_t i, std::uint32_t j) const {
  ECHOSLICE_ASSERT(i < tile_grid && j < tile_grid, "tile beyond the grid");
  const std::uint32_t x0 =
      valid.x + static_cast<std::uint32_t>(std::uint64_t{i} * valid.width / tile_grid);
  const std::uint32_t x1 =
      valid.x + static_cast<std::uint32_t>(std::uint64_t{i + 1} * valid.width / tile_grid);
  const std::uint32_t y0 =
      valid.y + static_cast<std::uint32_t>(std::uint64_t{j} * valid.height / tile_grid);
  const std::uint32_t y1 =
      valid.y + static_cast<std::uint32_t>(std::uint64_t{j + 1} * valid.height / tile_grid);
  return {x0, y0, x1 - x0, y1 - y0};
}

ScanStore::ScanStore(std::uint32_t capacity, std::optional<double> time_to_live_s,
                     std::uint32_t tile_grid)
    : capacity_(capacity),
      tile_grid_(tile_grid),
      time_to_live_s_(time_to_live_s),
      layers_(capacity) {
  ECHOSLICE_ASSERT(capacity >= 1, "the store holds at least one scan");
  ECHOSLICE_ASSERT(tile_grid >= 1, "at least one tile");
}

LayerUpload ScanStore::insert(const io::Scan& scan) {
  ECHOSLICE_ASSERT(empty() || scan.timestamp_s > newest().timestamp_s,
                   "scans enter the store in time order (io::TimestampOrder)");
  std::uint32_t target;
  if (size_ < capacity_) {
    target = (entry_ + size_) % capacity_;
    ++size_;
  } else {
    target = entry_;  // the oldest scan's layer
    entry_ = (entry_ + 1) % capacity_;
  }
  layers_[target] = describe(scan, tile_grid_);
  ++generation_;
  return {target, target == 0};
}

const StoredScan& ScanStore::layer(std::uint32_t index) const {
  ECHOSLICE_ASSERT(index < capacity_, "layer beyond the store (the parity layer mirrors 0)");
  return layers_[index];
}

const StoredScan& ScanStore::newest() const {
  ECHOSLICE_ASSERT(!empty(), "an empty store has no newest scan");
  return layers_[(entry_ + size_ - 1) % capacity_];
}

std::vector<std::uint32_t> ScanStore::live_layers() const {
  std::vector<std::uint32_t> live;
  live.reserve(size_);
  if (empty()) return live;
  const double newest_s = newest().timestamp_s;
  for (std::uint32_t i = 0; i < size_; ++i) {
    const std::uint32_t index = (entry_ + i) % capacity_;
    if (time_to_live_s_ && layers_[index].timestamp_s < newest_s - *time_to_live_s_) continue;
    live.push_back(index);
  }
  return live;
}

std::vector<LayerMove> ScanStore::set_capacity(std::uint32_t capacity) {
  ECHOSLICE_ASSERT(capacity >= 1, "the store holds at least one scan");
  const std::uint32_t kept = std::min(size_, capacity);
  std::vector<LayerMove> moves;
  std::vector<StoredScan> layers(capacity);
  for (std::uint32_t i = 0; i < kept; ++i) {
    const std::uint32_t from = (entry_ + size_ - kept + i) % capacity_;
    moves.push_back({from, i});
    layers[i] = layers_[from];
  }
  layers_ = std::move(layers);
  capacity_ = capacity;
  size_ = kept;
  entry_ = 0;
  ++generation_;
  return moves;
}

void ScanStore::set_time_to_live(std::optional<double> time_to_live_s) {
  time_to_live_s_ = time_to_live_s;
  ++generation_;
}

}  // namespace echoslice::reconstruction
