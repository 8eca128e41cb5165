#include "echoslice/render/window/window_context.hpp"

#include <algorithm>
#include <stdexcept>
#include <utility>

#include <epoxy/gl.h>
// epoxy provides the GL declarations; GLFW must not include its own.
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>
#include <fmt/format.h>

#include "gl/gl_debug.hpp"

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
  std::vector<InputEvent> events;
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
  // Input is queued for take_events(); a UI layer installed later chains these callbacks.
  glfwSetWindowUserPointer(impl->window, impl.get());
  const auto queue = [](GLFWwindow* w, InputEvent event) {
    auto* self = static_cast<Impl*>(glfwGetWindowUserPointer(w));
    double x = 0.0, y = 0.0;
    glfwGetCursorPos(w, &x, &y);
    if (event.kind != InputEvent::Kind::Move) {
      event.x = x;
      event.y = y;
    }
    event.shift = glfwGetKey(w, GLFW_KEY_LEFT_SHIFT) == GLFW_PRESS ||
                  glfwGetKey(w, GLFW_KEY_RIGHT_SHIFT) == GLFW_PRESS;
    event.control = glfwGetKey(w, GLFW_KEY_LEFT_CONTROL) == GLFW_PRESS ||
                    glfwGetKey(w, GLFW_KEY_RIGHT_CONTROL) == GLFW_PRESS;
    self->events.push_back(event);
  };
  static decltype(queue) push = queue;
  glfwSetMouseButtonCallback(impl->window, [](GLFWwindow* w, int button, int action, int) {
    InputEvent event;
    event.kind = InputEvent::Kind::Button;
    event.button = button == GLFW_MOUSE_BUTTON_LEFT ? 0 : button == GLFW_MOUSE_BUTTON_RIGHT ? 1 : 2;
    event.pressed = action == GLFW_PRESS;
    push(w, event);
  });
  glfwSetCursorPosCallback(impl->window, [](GLFWwindow* w, double x, double y) {
    InputEvent event;
    event.kind = InputEvent::Kind::Move;
    event.x = x;
    event.y = y;
    push(w, event);
  });
  glfwSetScrollCallback(impl->window, [](GLFWwindow* w, double, double dy) {
    InputEvent event;
    event.kind = InputEvent::Kind::Scroll;
    event.scroll = dy;
    push(w, event);
  });
  glfwSetCharCallback(impl->window, [](GLFWwindow* w, unsigned int codepoint) {
    InputEvent event;
    event.kind = InputEvent::Kind::Character;
    event.codepoint = codepoint;
    push(w, event);
  });
  glfwSetKeyCallback(impl->window, [](GLFWwindow* w, int key, int, int action, int) {
    if (key != GLFW_KEY_ESCAPE || action != GLFW_PRESS) return;
    InputEvent event;
    event.kind = InputEvent::Kind::Escape;
    push(w, event);
  });
  return std::unique_ptr<WindowContext>(new WindowContext(std::move(impl)));
}

WindowContext::WindowContext(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
WindowContext::~WindowContext() = default;

void WindowContext::make_current() { glfwMakeContextCurrent(impl_->window); }
void WindowContext::swap_buffers() { glfwSwapBuffers(impl_->window); }
bool WindowContext::should_close() const { return glfwWindowShouldClose(impl_->window) != 0; }
void WindowContext::poll_events() { glfwPollEvents(); }
void WindowContext::wait_events(double timeout_s) { glfwWaitEventsTimeout(timeout_s); }

std::vector<InputEvent> WindowContext::take_events() { return std::exchange(impl_->events, {}); }

void WindowContext::set_title(const std::string& title) {
  glfwSetWindowTitle(impl_->window, title.c_str());
}

void* WindowContext::native_handle() const { return impl_->window; }

io::RgbaImage WindowContext::read_back() const {
  io::RgbaImage image;
  image.width = framebuffer_width();
  image.height = framebuffer_height();
  image.pixels.resize(std::size_t{4} * image.width * image.height);
  glBindFramebuffer(GL_READ_FRAMEBUFFER, 0);
  glReadBuffer(GL_BACK);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadPixels(0, 0, static_cast<GLsizei>(image.width), static_cast<GLsizei>(image.height), GL_RGBA,
               GL_UNSIGNED_BYTE, image.pixels.data());
  // GL's row 0 is the bottom one.
  const std::size_t row = std::size_t{4} * image.width;
  for (std::uint32_t y = 0; y < image.height / 2; ++y) {
    std::swap_ranges(
        image.pixels.begin() + static_cast<std::ptrdiff_t>(y * row),
        image.pixels.begin() + static_cast<std::ptrdiff_t>((y + 1) * row),
        image.pixels.begin() + static_cast<std::ptrdiff_t>((image.height - 1 - y) * row));
  }
  return image;
}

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
