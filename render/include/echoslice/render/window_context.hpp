#pragma once
// An OpenGL 4.5 core context with a window, through GLFW (the viewer on the bridge).

#include <cstdint>
#include <memory>
#include <string>

namespace echoslice::render {

struct WindowOptions {
  std::uint32_t width = 1280;
  std::uint32_t height = 720;
  std::string title = "echoslice";
#ifdef NDEBUG
  bool debug_output = false;
#else
  bool debug_output = true;
#endif
};

class WindowContext {
 public:
  // Throws std::runtime_error with GLFW's description when no display or no 4.5 context.
  static std::unique_ptr<WindowContext> create(const WindowOptions& options = {});
  ~WindowContext();
  WindowContext(const WindowContext&) = delete;
  WindowContext& operator=(const WindowContext&) = delete;

  void make_current();
  void swap_buffers();
  bool should_close() const;
  void poll_events();
  std::uint32_t framebuffer_width() const;
  std::uint32_t framebuffer_height() const;
  std::string renderer() const;

 private:
  struct Impl;
  explicit WindowContext(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace echoslice::render
