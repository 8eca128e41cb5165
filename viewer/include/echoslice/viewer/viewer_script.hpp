#pragma once
// A test hook: scripted input for echoslice-view (--script FILE), one step per line, run one
// after the other while the window runs as it always does. The input goes through the same
// path as the mouse's and the keyboard's.
//
//   wait_frames N                 N more frames shown
//   wait_settled                  the frame shown was rendered with every command sent,
//                                 every stored scan has been in a rendered frame, the
//                                 newest is exact (not degraded by the frame-time budget),
//                                 and no newer one came for 1.5 s (nothing left to render)
//   wait_scans N                  N scans stored (the status says so)
//   drag BUTTON X0 Y0 X1 Y1 [shift]   BUTTON left|right|middle, window pixels from the top left
//   scroll NOTCHES
//   key C                         a shortcut character (s, o, g, …)
//   screenshot PATH               the window as shown (PNG, or any OpenImageIO format)
//   quit
// Blank lines and lines starting with # are skipped.

#include <filesystem>
#include <string>
#include <vector>

namespace echoslice::viewer {

struct ScriptStep {
  enum class Kind { WaitFrames, WaitSettled, WaitScans, Drag, Scroll, Key, Screenshot, Quit };
  Kind kind = Kind::Quit;
  int count = 0;   // wait_frames, wait_scans
  int button = 0;  // drag: 0 left, 1 right, 2 middle
  double x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  bool shift = false;
  double notches = 0.0;        // scroll
  char32_t character = 0;      // key
  std::filesystem::path path;  // screenshot
  int line = 0;                // in the script, for messages
};

// Throws std::runtime_error naming the file, the line and what is accepted.
std::vector<ScriptStep> read_viewer_script(const std::filesystem::path& file);

}  // namespace echoslice::viewer
