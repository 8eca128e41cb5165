#pragma once
// The GL side of the scan store: one 3D texture of n + 1 layers (the parity layer n
// duplicates layer 0) and the per-layer geometry the fragment shader maps plane points with.
// The texture keeps the first scan's precision (R8, R16 or R32F): 8-bit texels filter
// several times faster on llvmpipe, and a stream rarely changes pixel format; scans of
// another format are converted on upload (to [0, 1] for the normalised formats).
// Beside it, the seabed: a 2D texture whose texel (column, layer) is the row coordinate
// where that column's seabed begins (reconstruction/seabed.hpp), filtered like the scans.

#include <cstdint>
#include <vector>

#include "echoslice/io/core/scan.hpp"
#include "echoslice/reconstruction/scan_store.hpp"
#include "gl/gl_objects.hpp"

namespace echoslice::render::detail {

class ScanStoreGL {
 public:
  // Uploads the scan into `upload.layer` (and the parity layer), growing the texture's
  // width and height first if the scan is larger than every scan before it.
  void upload(const io::Scan& scan, const reconstruction::LayerUpload& upload,
              const reconstruction::ScanStore& store);
  // Rebuilds the texture after a capacity change by copying layers as `moves` says.
  void relayout(const std::vector<reconstruction::LayerMove>& moves,
                const reconstruction::ScanStore& store);

  void bind(GLuint texture_unit, GLuint layer_binding) const;
  // Whether a stored scan has a seabed: the slices then sample it (SliceVariant::seabed).
  bool has_seabed() const { return seabed_layers_ > 0; }
  void bind_seabed(GLuint texture_unit) const;
  std::uint32_t width() const { return width_; }
  std::uint32_t height() const { return height_; }
  std::uint32_t layer_count() const { return layer_count_; }

 private:
  void allocate(std::uint32_t width, std::uint32_t height, std::uint32_t layer_count,
                const std::vector<reconstruction::LayerMove>& keep);
  GLenum internal_format_ = 0;
  void write_layer_descriptors(const reconstruction::ScanStore& store);
  void write_layer_descriptor(const reconstruction::ScanStore& store, std::uint32_t layer);
  std::uint32_t described_layers_ = 0;
  void write_seabed_rows(const reconstruction::ScanStore& store);
  void write_seabed_row(const reconstruction::ScanStore& store, std::uint32_t layer);
  GLTexture seabed_;
  std::vector<std::uint8_t> layer_has_seabed_;  // per layer of the store
  std::uint32_t seabed_layers_ = 0;

  GLTexture texture_;
  GLBuffer layers_;
  std::uint32_t width_ = 0;
  std::uint32_t height_ = 0;
  std::uint32_t layer_count_ = 0;
};

}  // namespace echoslice::render::detail
