#include "echoslice/reconstruction/scan_store.hpp"

#include <algorithm>
#include <array>
#include <cstring>
#include <limits>

#include "echoslice/io/core/assert.hpp"

namespace echoslice::reconstruction {

namespace {

// The intensity range (as Scan::intensity gives it) over columns [u0, u1) and rows [v0, v1):
// min and max of the raw values first, normalised once — the store does this for every
// scan, on the render thread, so it reads the bytes directly rather than pixel by pixel.
template <class T>
std::array<float, 2> raw_range(const io::Scan& scan, std::uint32_t u0, std::uint32_t u1,
                               std::uint32_t v0, std::uint32_t v1, float scale) {
  T lo = std::numeric_limits<T>::max();
  T hi = std::numeric_limits<T>::lowest();
  for (std::uint32_t v = v0; v < v1; ++v) {
    const std::uint8_t* row = scan.pixels.data() + (std::size_t{v} * scan.width + u0) * sizeof(T);
    for (std::uint32_t u = u0; u < u1; ++u, row += sizeof(T)) {
      T value;
      std::memcpy(&value, row, sizeof(T));
      lo = std::min(lo, value);
      hi = std::max(hi, value);
    }
  }
  if (u0 >= u1 || v0 >= v1) {
    return {std::numeric_limits<float>::infinity(), -std::numeric_limits<float>::infinity()};
  }
  return {static_cast<float>(lo) / scale, static_cast<float>(hi) / scale};
}

std::array<float, 2> range_over(const io::Scan& scan, std::uint32_t u0, std::uint32_t u1,
                                std::uint32_t v0, std::uint32_t v1) {
  ECHOSLICE_ASSERT(u1 <= scan.width && v1 <= scan.height &&
                       scan.pixels.size() >= std::size_t{scan.width} * scan.height *
                                                 io::bytes_per_pixel(scan.pixel_format),
                   "the range lies inside the scan's pixels");
  switch (scan.pixel_format) {
    case io::PixelFormat::U8:
      return raw_range<std::uint8_t>(scan, u0, u1, v0, v1, 255.0f);
    case io::PixelFormat::U16:
      return raw_range<std::uint16_t>(scan, u0, u1, v0, v1, 65535.0f);
    case io::PixelFormat::F32:
      return raw_range<float>(scan, u0, u1, v0, v1, 1.0f);
  }
  ECHOSLICE_ASSERT(false, "unsupported pixel format");
  return {0.0f, 0.0f};
}

// `valid`: the scan's valid extent less its near field.
StoredScan describe(const io::Scan& scan, const io::PixelRect& valid, std::uint32_t grid) {
  StoredScan stored;
  stored.sequence = scan.sequence;
  stored.timestamp_s = scan.timestamp_s;
  stored.pose = scan.pose;
  stored.geometry = scan.geometry;
  stored.width = scan.width;
  stored.height = scan.height;
  stored.valid = valid;
  stored.metadata = scan.metadata;
  stored.intensities = summarise_intensities(scan, valid);
  const auto whole =
      range_over(scan, valid.x, valid.x + valid.width, valid.y, valid.y + valid.height);
  stored.min_intensity = whole[0];
  stored.max_intensity = whole[1];
  stored.tile_grid = grid;
  stored.tile_ranges.resize(std::size_t{grid} * grid);
  for (std::uint32_t j = 0; j < grid; ++j) {
    for (std::uint32_t i = 0; i < grid; ++i) {
      const io::PixelRect t = stored.tile(i, j);
      // One pixel around the tile too, clamped to the valid extent (a single tile is the
      // whole extent).
      const std::uint32_t u0 = t.x > valid.x ? t.x - 1 : t.x;
      const std::uint32_t v0 = t.y > valid.y ? t.y - 1 : t.y;
      const std::uint32_t u1 = std::min(t.x + t.width + 1, valid.x + valid.width);
      const std::uint32_t v1 = std::min(t.y + t.height + 1, valid.y + valid.height);
      stored.tile_ranges[std::size_t{j} * grid + i] =
          grid == 1 ? whole : range_over(scan, u0, u1, v0, v1);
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
                     std::uint32_t tile_grid, NearField near_field, Seabed seabed)
    : capacity_(capacity),
      tile_grid_(tile_grid),
      near_field_(near_field),
      seabed_(seabed),
      time_to_live_s_(time_to_live_s),
      layers_(capacity) {
  ECHOSLICE_ASSERT(capacity >= 1, "the store holds at least one scan");
  ECHOSLICE_ASSERT(tile_grid >= 1, "at least one tile");
}

LayerUpload ScanStore::insert(const io::Scan& scan) {
  ECHOSLICE_ASSERT(empty() || scan.timestamp_s > newest().timestamp_s,
                   "scans enter the store in time order (io::TimestampOrder)");
  if (scan.starts_survey) {  // a new survey: the store begins afresh, at layer 0
    size_ = 0;
    entry_ = 0;
  }
  std::uint32_t target;
  if (size_ < capacity_) {
    target = (entry_ + size_) % capacity_;
    ++size_;
  } else {
    target = entry_;  // the oldest scan's layer
    entry_ = (entry_ + 1) % capacity_;
  }
  const io::PixelRect valid = near_field_.apply(scan, scan.valid_rect());
  layers_[target] = describe(scan, valid, tile_grid_);
  SeabedRows rows = seabed_rows(scan, valid, seabed_);
  layers_[target].seabed_rows = std::move(rows.seabed_rows);
  layers_[target].bottom_rows = std::move(rows.bottom_rows);
  layers_[target].bottom_from_sounder = rows.from_sounder;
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
