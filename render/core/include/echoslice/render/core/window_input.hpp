#pragma once
// What a window reports and where a frame lies in it: plain values, GL- and GLFW-free, so
// that a viewer's interaction logic is built and tested without a window (the window itself is
// render/window).

#include <cstdint>

namespace echoslice::render {

// What the user did, in window coordinates (pixels from the top left), GLFW-free so that a
// viewer's interaction logic can be tested without a window.
struct InputEvent {
  enum class Kind {
    Button,     // `button` (0 left, 1 right, 2 middle) `pressed` or released at x, y
    Move,       // the cursor moved to x, y
    Scroll,     // `scroll` notches (positive: away from the user)
    Character,  // a typed character (`codepoint`), for shortcuts
    Escape,
  };
  Kind kind = Kind::Move;
  double x = 0.0;
  double y = 0.0;
  int button = 0;
  bool pressed = false;
  double scroll = 0.0;
  char32_t codepoint = 0;
  bool shift = false;
  bool control = false;
};

// Where the frame lies in the window, pixels from the top left.
struct PresentedRect {
  double x = 0.0;
  double y = 0.0;
  double width = 0.0;
  double height = 0.0;
};

// The largest rectangle of the image's aspect centred in the window.
PresentedRect fit_rect(std::uint32_t image_width, std::uint32_t image_height,
                       std::uint32_t window_width, std::uint32_t window_height);

}  // namespace echoslice::render
