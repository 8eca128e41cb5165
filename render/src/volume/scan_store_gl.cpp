#include "volume/scan_store_gl.hpp"

#include <algorithm>
#include <array>
#include <stdexcept>

#include <fmt/format.h>

#include "echoslice/io/core/assert.hpp"

namespace echoslice::render::detail {

namespace {

// std430 image of the shaders' `Layer` (common.glsl).
struct LayerDescriptor {
  std::array<float, 4> geometry;
  std::array<float, 4> valid;
  std::array<std::int32_t, 4> kind;
};
static_assert(sizeof(LayerDescriptor) == 48);

LayerDescriptor describe(const reconstruction::StoredScan& scan) {
  LayerDescriptor d{};
  if (const auto* g = std::get_if<io::CartesianGeometry>(&scan.geometry)) {
    d.geometry = {static_cast<float>(g->spacing_m[0]), static_cast<float>(g->spacing_m[1]),
                  static_cast<float>(g->origin_m[0]), static_cast<float>(g->origin_m[1])};
    d.kind = {0, static_cast<std::int32_t>(scan.width), static_cast<std::int32_t>(scan.height), 0};
  } else {
    const auto& f = std::get<io::FanGeometry>(scan.geometry);
    constexpr double kRad = 3.14159265358979323846 / 180.0;
    // Per-beam angle lists are mapped as the uniform fan between their outer edges.
    const auto edges = io::fan_edge_angles_deg(f);
    d.geometry = {static_cast<float>(edges[0] * kRad), static_cast<float>(edges[1] * kRad),
                  static_cast<float>(f.range_start_m), static_cast<float>(f.range_stop_m)};
    d.kind = {1, static_cast<std::int32_t>(scan.width), static_cast<std::int32_t>(scan.height), 0};
  }
  d.valid = {static_cast<float>(scan.valid.x), static_cast<float>(scan.valid.y),
             static_cast<float>(scan.valid.x + scan.valid.width),
             static_cast<float>(scan.valid.y + scan.valid.height)};
  return d;
}

GLenum upload_type(io::PixelFormat format) {
  switch (format) {
    case io::PixelFormat::U8:
      return GL_UNSIGNED_BYTE;
    case io::PixelFormat::U16:
      return GL_UNSIGNED_SHORT;
    case io::PixelFormat::F32:
      return GL_FLOAT;
  }
  return GL_UNSIGNED_BYTE;
}

}  // namespace

void ScanStoreGL::allocate(std::uint32_t width, std::uint32_t height, std::uint32_t layer_count,
                           const std::vector<reconstruction::LayerMove>& keep) {
  GLTexture texture = create_texture(GL_TEXTURE_3D);
  while (glGetError() != GL_NO_ERROR) {
  }
  glTextureStorage3D(texture.get(), 1, internal_format_, static_cast<GLsizei>(width),
                     static_cast<GLsizei>(height), static_cast<GLsizei>(layer_count));
  if (const GLenum error = glGetError(); error != GL_NO_ERROR) {
    // A configuration problem (a store too large for this machine): start-up error.
    throw std::runtime_error(fmt::format(
        "cannot allocate the scan store: {} × {} × {} texels ({} MiB) failed with GL error "
        "0x{:04x}; lower store.capacity (--capacity)",
        width, height, layer_count,
        static_cast<double>(width) * height * layer_count *
            (internal_format_ == GL_R8    ? 1
             : internal_format_ == GL_R16 ? 2
                                          : 4) /
            (1 << 20),
        error));
  }
  glTextureParameteri(texture.get(), GL_TEXTURE_MIN_FILTER, GL_LINEAR);
  glTextureParameteri(texture.get(), GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  for (GLenum wrap : {GL_TEXTURE_WRAP_S, GL_TEXTURE_WRAP_T, GL_TEXTURE_WRAP_R}) {
    glTextureParameteri(texture.get(), wrap, GL_CLAMP_TO_EDGE);
  }
  // Layers outside a scan's own extent read as zero.
  const float zero = 0.0f;
  glClearTexImage(texture.get(), 0, GL_RED, GL_FLOAT, &zero);
  if (texture_) {
    const auto copy_w = static_cast<GLsizei>(std::min(width, width_));
    const auto copy_h = static_cast<GLsizei>(std::min(height, height_));
    for (const auto& move : keep) {
      glCopyImageSubData(texture_.get(), GL_TEXTURE_3D, 0, 0, 0, static_cast<GLint>(move.from),
                         texture.get(), GL_TEXTURE_3D, 0, 0, 0, static_cast<GLint>(move.to), copy_w,
                         copy_h, 1);
      if (move.to == 0 && layer_count > 1) {
        glCopyImageSubData(texture_.get(), GL_TEXTURE_3D, 0, 0, 0, static_cast<GLint>(move.from),
                           texture.get(), GL_TEXTURE_3D, 0, 0, 0,
                           static_cast<GLint>(layer_count - 1), copy_w, copy_h, 1);
      }
    }
  }
  texture_ = std::move(texture);
  width_ = width;
  height_ = height;
  layer_count_ = layer_count;
  seabed_ = create_texture(GL_TEXTURE_2D);
  glTextureStorage2D(seabed_.get(), 1, GL_R32F, static_cast<GLsizei>(width),
                     static_cast<GLsizei>(layer_count));
  glTextureParameteri(seabed_.get(), GL_TEXTURE_MIN_FILTER, GL_LINEAR);
  glTextureParameteri(seabed_.get(), GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  glTextureParameteri(seabed_.get(), GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
  glTextureParameteri(seabed_.get(), GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
}

namespace {

// Finite, so that filtering between a column with a seabed and one without never meets
// 0 · ∞; far beyond any row.
constexpr float kNoSeabedTexel = 1.0e6f;

}  // namespace

void ScanStoreGL::write_seabed_row(const reconstruction::ScanStore& store, std::uint32_t layer) {
  const std::vector<float>& rows = store.layer(layer).seabed_rows;
  std::vector<float> texels(width_, kNoSeabedTexel);
  for (std::size_t c = 0; c < rows.size() && c < texels.size(); ++c) {
    texels[c] = std::min(rows[c], kNoSeabedTexel);
  }
  auto write = [&](std::uint32_t y) {
    glTextureSubImage2D(seabed_.get(), 0, 0, static_cast<GLint>(y), static_cast<GLsizei>(width_), 1,
                        GL_RED, GL_FLOAT, texels.data());
  };
  write(layer);
  if (layer == 0 && layer_count_ > 1) write(layer_count_ - 1);
  layer_has_seabed_.resize(store.capacity(), 0);
  const std::uint8_t has = rows.empty() ? 0 : 1;
  seabed_layers_ += has;
  seabed_layers_ -= layer_has_seabed_[layer];
  layer_has_seabed_[layer] = has;
}

void ScanStoreGL::write_seabed_rows(const reconstruction::ScanStore& store) {
  layer_has_seabed_.assign(store.capacity(), 0);
  seabed_layers_ = 0;
  for (std::uint32_t layer = 0; layer < store.capacity(); ++layer) write_seabed_row(store, layer);
}

void ScanStoreGL::bind_seabed(GLuint texture_unit) const {
  ECHOSLICE_ASSERT(seabed_, "bind_seabed() before the first upload");
  glBindTextureUnit(texture_unit, seabed_.get());
}

void ScanStoreGL::upload(const io::Scan& scan, const reconstruction::LayerUpload& upload,
                         const reconstruction::ScanStore& store) {
  if (internal_format_ == 0) {
    internal_format_ = scan.pixel_format == io::PixelFormat::U8    ? GL_R8
                       : scan.pixel_format == io::PixelFormat::U16 ? GL_R16
                                                                   : GL_R32F;
  }
  if (!texture_ || scan.width > width_ || scan.height > height_ ||
      layer_count_ != store.layer_count()) {
    // Keep every other stored layer where it is.
    std::vector<reconstruction::LayerMove> keep;
    if (texture_) {
      for (std::uint32_t layer = 0; layer < std::min(layer_count_ - 1, store.capacity()); ++layer) {
        if (layer != upload.layer) keep.push_back({layer, layer});
      }
    }
    allocate(std::max(width_, scan.width), std::max(height_, scan.height), store.layer_count(),
             keep);
    write_seabed_rows(store);
  }
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  const auto w = static_cast<GLsizei>(scan.width);
  const auto h = static_cast<GLsizei>(scan.height);
  // Texels beyond the scan's extent in a wider layer are cleared, so nothing older leaks.
  if (scan.width < width_ || scan.height < height_) {
    const float zero = 0.0f;
    glClearTexSubImage(texture_.get(), 0, 0, 0, static_cast<GLint>(upload.layer),
                       static_cast<GLsizei>(width_), static_cast<GLsizei>(height_), 1, GL_RED,
                       GL_FLOAT, &zero);
  }
  glTextureSubImage3D(texture_.get(), 0, 0, 0, static_cast<GLint>(upload.layer), w, h, 1, GL_RED,
                      upload_type(scan.pixel_format), scan.pixels.data());
  if (upload.also_parity_layer) {
    glTextureSubImage3D(texture_.get(), 0, 0, 0, static_cast<GLint>(layer_count_ - 1), w, h, 1,
                        GL_RED, upload_type(scan.pixel_format), scan.pixels.data());
  }
  write_layer_descriptor(store, upload.layer);
  write_seabed_row(store, upload.layer);
}

void ScanStoreGL::relayout(const std::vector<reconstruction::LayerMove>& moves,
                           const reconstruction::ScanStore& store) {
  if (!texture_) return;
  allocate(width_, height_, store.layer_count(), moves);
  write_layer_descriptors(store);
  write_seabed_rows(store);
}

void ScanStoreGL::write_layer_descriptor(const reconstruction::ScanStore& store,
                                         std::uint32_t layer) {
  if (!layers_ || described_layers_ != store.capacity()) {
    write_layer_descriptors(store);
    return;
  }
  // One scan arrived: only its layer's 48 bytes change.
  const LayerDescriptor descriptor = describe(store.layer(layer));
  glNamedBufferSubData(layers_.get(), static_cast<GLintptr>(layer * sizeof(LayerDescriptor)),
                       sizeof(LayerDescriptor), &descriptor);
}

void ScanStoreGL::write_layer_descriptors(const reconstruction::ScanStore& store) {
  described_layers_ = store.capacity();
  std::vector<LayerDescriptor> descriptors(store.capacity());
  for (std::uint32_t layer = 0; layer < store.capacity(); ++layer) {
    descriptors[layer] = describe(store.layer(layer));
  }
  if (!layers_) layers_ = create_buffer();
  // All layers: after a (re)allocation or a capacity change.
  glNamedBufferData(layers_.get(),
                    static_cast<GLsizeiptr>(descriptors.size() * sizeof(LayerDescriptor)),
                    descriptors.data(), GL_DYNAMIC_DRAW);
}

void ScanStoreGL::bind(GLuint texture_unit, GLuint layer_binding) const {
  ECHOSLICE_ASSERT(texture_, "bind() before the first upload");
  glBindTextureUnit(texture_unit, texture_.get());
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, layer_binding, layers_.get());
}

}  // namespace echoslice::render::detail
