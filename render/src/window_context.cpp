#include "echoslice/render/window_context.hpp"

#include <stdexcept>

#include <epoxy/gl.h>
// epoxy provides the GL declarations; GLFW must not include its own.
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>
#include <fmt/format.h>

#include "gl_debug.hpp"

namespace echoslice::render {

namespace {

std::string glfw_error() {
  const char* description = nullptr;
  const int code = glfwGetError(&description);
  return code == GLFW_NO_ERROR ? "no GLFW error" : fmt::format("{} (0x{:x})", description, code);
}

}  // namespace

struct WindowContext::Impl {
  GLFWwindow* window = nullptr;
  ~Impl() {
    if (window != nullptr) glfwDestroyWindow(window);
    glfwTerminate();
  }
};

std::unique_ptr<WindowContext> WindowContext::create(const WindowOptions& options) {
  if (glfwInit() != GLFW_TRUE) {
    throw std::runtime_error("GLFW: cannot initialise: " + glfw_error() +
                             " (is there a display? DISPLAY or WAYLAND_DISPLAY)");
  }
  auto impl = std::make_unique<Impl>();
  glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 4);
  glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 5);
  glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
  glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
  glfwWindowHint(GLFW_OPENGL_DEBUG_CONTEXT, options.debug_output ? GLFW_TRUE : GLFW_FALSE);
  impl->window = glfwCreateWindow(static_cast<int>(options.width), static_cast<int>(options.height),
                                  options.title.c_str(), nullptr, nullptr);
  if (impl->window == nullptr) {
    throw std::runtime_error("GLFW: cannot create an OpenGL 4.5 core window: " + glfw_error());
  }
  glfwMakeContextCurrent(impl->window);
  if (options.debug_output) detail::install_debug_output();
  return std::unique_ptr<WindowContext>(new WindowContext(std::move(impl)));
}

WindowContext::WindowContext(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
WindowContext::~WindowContext() = default;

void WindowContext::make_current() { glfwMakeContextCurrent(impl_->window); }
void WindowContext::swap_buffers() { glfwSwapBuffers(impl_->window); }
bool WindowContext::should_close() const { return glfwWindowShouldClose(impl_->window) != 0; }
void WindowContext::poll_events() { glfwPollEvents(); }

std::uint32_t WindowContext::framebuffer_width() const {
  int w = 0, h = 0;
  glfwGetFramebufferSize(impl_->window, &w, &h);
  return static_cast<std::uint32_t>(w);
}

std::uint32_t WindowContext::framebuffer_height() const {
  int w = 0, h = 0;
  glfwGetFramebufferSize(impl_->window, &w, &h);
  return static_cast<std::uint32_t>(h);
}

std::string WindowContext::renderer() const {
  return reinterpret_cast<const char*>(glGetString(GL_RENDERER));
}

}  // namespace echoslice::render
