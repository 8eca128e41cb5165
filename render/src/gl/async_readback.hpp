#pragma once
// Frames read back without waiting for the GPU: glReadPixels into one of two pixel buffer
// objects, behind a fence; the pixels are taken out later, when the fence has signalled (or
// by waiting on it), so the GPU's work on a frame overlaps whatever the render thread does
// meanwhile (in the daemon: waiting for scans). Render-thread only.

#include <array>
#include <cstdint>
#include <optional>

#include <epoxy/gl.h>

#include "echoslice/io/core/rgba_image.hpp"
#include "gl/gl_objects.hpp"

namespace echoslice::render::detail {

class AsyncReadback {
 public:
  static constexpr std::uint32_t kSlots = 2;

  AsyncReadback() = default;
  ~AsyncReadback();
  AsyncReadback(const AsyncReadback&) = delete;
  AsyncReadback& operator=(const AsyncReadback&) = delete;

  // Starts reading `framebuffer`'s colour attachment 0 (RGBA8, width × height). Asserts that
  // a slot is free (in_flight() < kSlots).
  void start(GLuint framebuffer, std::uint32_t width, std::uint32_t height);
  // Whether the oldest readback has finished on the GPU (false when none is in flight).
  bool ready();
  // The oldest readback's pixels, row 0 at the top; waits for the GPU if it is not done.
  // Nothing when none is in flight.
  std::optional<io::RgbaImage> collect();
  std::uint32_t in_flight() const { return count_; }

 private:
  struct Slot {
    GLBuffer pbo;
    std::size_t capacity = 0;  // bytes
    GLsync fence = nullptr;
    std::uint32_t width = 0;
    std::uint32_t height = 0;
  };
  std::array<Slot, kSlots> slots_;
  std::uint32_t oldest_ = 0;
  std::uint32_t count_ = 0;
};

}  // namespace echoslice::render::detail
