#include "gl/async_readback.hpp"

#include <cstring>
#include <limits>

#include "echoslice/io/core/assert.hpp"

namespace echoslice::render::detail {

AsyncReadback::~AsyncReadback() {
  for (Slot& slot : slots_) {
    if (slot.fence != nullptr) glDeleteSync(slot.fence);
  }
}

void AsyncReadback::start(GLuint framebuffer, std::uint32_t width, std::uint32_t height) {
  ECHOSLICE_ASSERT(count_ < kSlots, "collect a frame before starting a third readback");
  Slot& slot = slots_[(oldest_ + count_) % kSlots];
  const std::size_t bytes = std::size_t{width} * height * 4;
  if (!slot.pbo || slot.capacity != bytes) {
    slot.pbo = create_buffer();
    // STREAM_READ: written once by GL, read once by the CPU.
    glNamedBufferData(slot.pbo.get(), static_cast<GLsizeiptr>(bytes), nullptr, GL_STREAM_READ);
    slot.capacity = bytes;
  }
  glBindFramebuffer(GL_READ_FRAMEBUFFER, framebuffer);
  glBindBuffer(GL_PIXEL_PACK_BUFFER, slot.pbo.get());
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  // With a pack buffer bound the pointer is an offset into it: the call returns without
  // waiting for the frame.
  glReadPixels(0, 0, static_cast<GLsizei>(width), static_cast<GLsizei>(height), GL_RGBA,
               GL_UNSIGNED_BYTE, nullptr);
  glBindBuffer(GL_PIXEL_PACK_BUFFER, 0);
  glBindFramebuffer(GL_READ_FRAMEBUFFER, 0);
  slot.fence = glFenceSync(GL_SYNC_GPU_COMMANDS_COMPLETE, 0);
  glFlush();  // the fence must reach the GPU for ready() to ever see it signalled
  slot.width = width;
  slot.height = height;
  ++count_;
}

bool AsyncReadback::ready() {
  if (count_ == 0) return false;
  const GLenum state = glClientWaitSync(slots_[oldest_].fence, 0, 0);
  return state == GL_ALREADY_SIGNALED || state == GL_CONDITION_SATISFIED;
}

std::optional<io::RgbaImage> AsyncReadback::collect() {
  if (count_ == 0) return std::nullopt;
  Slot& slot = slots_[oldest_];
  const GLenum state = glClientWaitSync(slot.fence, GL_SYNC_FLUSH_COMMANDS_BIT,
                                        std::numeric_limits<GLuint64>::max());
  ECHOSLICE_ASSERT(state != GL_WAIT_FAILED, "glClientWaitSync failed");
  glDeleteSync(slot.fence);
  slot.fence = nullptr;
  io::RgbaImage image;
  image.width = slot.width;
  image.height = slot.height;
  image.pixels.resize(slot.capacity);
  const auto* mapped = static_cast<const std::uint8_t*>(glMapNamedBufferRange(
      slot.pbo.get(), 0, static_cast<GLsizeiptr>(slot.capacity), GL_MAP_READ_BIT));
  ECHOSLICE_ASSERT(mapped != nullptr, "glMapNamedBufferRange of a pixel pack buffer failed");
  // GL's row 0 is the bottom; images have row 0 at the top: flipped while copied out.
  const std::size_t row = std::size_t{slot.width} * 4;
  for (std::uint32_t y = 0; y < slot.height; ++y) {
    std::memcpy(image.pixels.data() + y * row, mapped + (slot.height - 1 - y) * row, row);
  }
  glUnmapNamedBuffer(slot.pbo.get());
  oldest_ = (oldest_ + 1) % kSlots;
  --count_;
  return image;
}

}  // namespace echoslice::render::detail
