#pragma once
// A headless OpenGL 4.5 core context through EGL: Mesa's surfaceless platform where it
// exists (llvmpipe on machines without a GPU), else the first EGL device
// (EGL_EXT_platform_device, vendor drivers). Current on the creating thread, which becomes
// the render thread.

#include <memory>
#include <string>

namespace echoslice::render {

struct HeadlessContextOptions {
  // Route KHR_debug messages to the log; on by default in debug builds.
#ifdef NDEBUG
  bool debug_output = false;
#else
  bool debug_output = true;
#endif
};

class HeadlessContext {
 public:
  // Throws std::runtime_error naming the EGL step that failed and its error code.
  static std::unique_ptr<HeadlessContext> create(const HeadlessContextOptions& options = {});
  ~HeadlessContext();
  HeadlessContext(const HeadlessContext&) = delete;
  HeadlessContext& operator=(const HeadlessContext&) = delete;

  void make_current();
  std::string platform() const;  // "surfaceless" or "device"
  std::string renderer() const;  // GL_RENDERER, e.g. "llvmpipe (LLVM 15.0.6, 256 bits)"
  std::string version() const;   // GL_VERSION

 private:
  struct Impl;
  explicit HeadlessContext(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace echoslice::render
