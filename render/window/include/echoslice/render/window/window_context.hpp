#pragma once
// An OpenGL 4.5 core context with a window, through GLFW (the viewer on the bridge).

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "echoslice/io/core/rgba_image.hpp"
#include "echoslice/render/core/window_input.hpp"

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
  // Waits for input up to `timeout_s`, then collects it (a UI loop that does not spin).
  void wait_events(double timeout_s);
  // The input since the last call (collected by poll_events).
  std::vector<InputEvent> take_events();
  void set_title(const std::string& title);
  // The back buffer's pixels, row 0 at the top (a screenshot, before swap_buffers).
  io::RgbaImage read_back() const;
  // GLFWwindow*, for the UI layer (window_ui.hpp).
  void* native_handle() const;
  std::uint32_t framebuffer_width() const;
  std::uint32_t framebuffer_height() const;
  std::string renderer() const;

 private:
  struct Impl;
  explicit WindowContext(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace echoslice::render
