#pragma once
// Dear ImGui on a WindowContext (its GLFW and OpenGL 3 backends, from Debian's libimgui-dev):
// the viewer's control panel. The widgets themselves are ImGui calls between begin_frame and
// end_frame, GL-free; only this layer draws.

#include <memory>

#include "echoslice/render/window/window_context.hpp"

namespace echoslice::render {

class WindowUi {
 public:
  explicit WindowUi(WindowContext& window);  // after the window's own input callbacks
  ~WindowUi();
  WindowUi(const WindowUi&) = delete;
  WindowUi& operator=(const WindowUi&) = delete;

  void begin_frame();
  void end_frame();  // draws the widgets over what is in the framebuffer
  // Whether the panel has the mouse or the keyboard (the view should not take the input).
  bool wants_mouse() const;
  bool wants_keyboard() const;
};

}  // namespace echoslice::render
