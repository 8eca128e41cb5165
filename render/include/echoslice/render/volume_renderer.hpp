#pragma once
// Direct volume rendering of the stored scans without a voxel grid (Paper D, D.4): the
// bounding box of the live scans is cut by view-aligned planes; a geometry shader
// intersects every hexahedron with each plane; fragments sample the scans' 3D texture.
// Render-thread only: construct, insert and render with the GL context current.

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <vector>

#include "echoslice/io/core/rgba_image.hpp"
#include "echoslice/io/core/scan.hpp"
#include "echoslice/io/core/scan_bounds.hpp"
#include "echoslice/reconstruction/scan_store.hpp"
#include "echoslice/render/core/render_settings.hpp"

namespace echoslice::render {

class VolumeRenderer {
 public:
  // A store of `capacity` scans, each cut into tile_grid × tile_grid tiles whose hexahedra
  // are left out where the transfer function makes them transparent (docs/performance.md),
  // and the rows of `near_field` left out of each (reconstruction/near_field.hpp); `seabed`
  // says which scans' sea bottom is found and the rows below it marked (seabed.hpp).
  // Throws std::runtime_error if the shaders do not build or the capacity exceeds
  // largest_capacity().
  explicit VolumeRenderer(std::uint32_t capacity,
                          std::optional<double> time_to_live_s = std::nullopt,
                          std::uint32_t tile_grid = kDefaultTileGrid,
                          reconstruction::NearField near_field = {},
                          reconstruction::Seabed seabed = {});
  static constexpr std::uint32_t kDefaultTileGrid = 1;
  ~VolumeRenderer();
  VolumeRenderer(const VolumeRenderer&) = delete;
  VolumeRenderer& operator=(const VolumeRenderer&) = delete;

  // Stores a validated scan: one layer upload, two into layer 0. Refused, with the reason:
  // a scan larger than the GL's largest 3D texture side, or one whose timestamp is not later
  // than the newest stored scan's (the store is in time order).
  // `on_stored` as for insert_batch.
  io::Status insert(const io::Scan& scan,
                    const std::function<void(const io::Scan&, const reconstruction::StoredScan&)>&
                        on_stored = {});
  // Stores scans in order, as insert() would one by one, but writes each texture layer once,
  // with the last of them that lands there: the ones before it would be evicted before any
  // frame could show them (a render thread that lags takes a whole batch from its queue).
  // One status per scan. `on_stored` (if given) sees each stored scan with what the store
  // keeps of it, right after it is stored (school detection follows the pings so).
  using OnStored = std::function<void(const io::Scan&, const reconstruction::StoredScan&)>;
  std::vector<io::Status> insert_batch(const std::vector<io::Scan>& scans,
                                       const OnStored& on_stored = {});
  // Throws std::runtime_error beyond largest_capacity().
  void set_capacity(std::uint32_t capacity);

  // The most scans a store can hold on the current context (GL_MAX_3D_TEXTURE_SIZE − 1 for
  // the parity layer), and the largest scan side it accepts.
  static std::uint32_t largest_capacity();
  static std::uint32_t largest_scan_side();

  // Renders and reads back one frame (one readback).
  io::RgbaImage render(const RenderSettings& settings);

  // Asynchronous readback through two pixel buffer objects: renders like render() and starts
  // reading the frame back behind a fence, without waiting for the GPU; collect_frame() takes
  // it out later (the same pixels as render()). At most two frames in flight (asserted).
  void render_async(const RenderSettings& settings);
  // Whether collect_frame() would not wait: the GPU is done with the oldest frame in flight.
  bool frame_ready();
  // The oldest frame in flight, waiting for the GPU if it is not done; nothing when none is.
  std::optional<io::RgbaImage> collect_frame();
  std::uint32_t frames_in_flight() const;

  // Benchmark floor (not a rendering): the same number of planes as `settings` gives, drawn
  // as screen-aligned quads of `covered_pixels` each, one texture tap per fragment, blended,
  // composited and read back like a frame. Call after render() with the same settings.
  io::RgbaImage render_floor(const RenderSettings& settings, std::uint64_t covered_pixels);

  const reconstruction::ScanStore& store() const;
  // World bounds of the live scans.
  io::Aabb live_bounds();
  // The camera of a frame whose settings.camera is none: the live scans framed for the
  // settings' transfer function and aspect (render/core framing.hpp); worked out again only
  // when the live set, the transfer function or the aspect changes.
  Camera default_camera(const RenderSettings& settings);
  const FrameStats& last_frame() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace echoslice::render
