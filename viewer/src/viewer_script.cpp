#include "echoslice/viewer/viewer_script.hpp"

#include <fstream>
#include <sstream>
#include <stdexcept>

#include <fmt/format.h>

namespace echoslice::viewer {

std::vector<ScriptStep> read_viewer_script(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw std::runtime_error(fmt::format("{}: cannot read the script", file.string()));
  std::vector<ScriptStep> steps;
  std::string text;
  for (int line = 1; std::getline(in, text); ++line) {
    std::istringstream words(text);
    std::string command;
    if (!(words >> command) || command.starts_with("#")) continue;
    const auto fail = [&](const std::string& what) {
      throw std::runtime_error(fmt::format("{}:{}: {}: {}", file.string(), line, command, what));
    };
    ScriptStep step;
    step.line = line;
    if (command == "wait_frames") {
      step.kind = ScriptStep::Kind::WaitFrames;
      if (!(words >> step.count) || step.count < 1) fail("expected a count of frames (≥ 1)");
    } else if (command == "wait_scans") {
      step.kind = ScriptStep::Kind::WaitScans;
      if (!(words >> step.count) || step.count < 1) fail("expected a count of scans (≥ 1)");
    } else if (command == "wait_settled") {
      step.kind = ScriptStep::Kind::WaitSettled;
    } else if (command == "drag") {
      step.kind = ScriptStep::Kind::Drag;
      std::string button;
      if (!(words >> button >> step.x0 >> step.y0 >> step.x1 >> step.y1)) {
        fail("expected BUTTON X0 Y0 X1 Y1 [shift]");
      }
      if (button == "left") {
        step.button = 0;
      } else if (button == "right") {
        step.button = 1;
      } else if (button == "middle") {
        step.button = 2;
      } else {
        fail(fmt::format("button \"{}\" is not left, right or middle", button));
      }
      std::string modifier;
      if (words >> modifier) {
        if (modifier != "shift") fail(fmt::format("\"{}\" is not a modifier (shift)", modifier));
        step.shift = true;
      }
    } else if (command == "scroll") {
      step.kind = ScriptStep::Kind::Scroll;
      if (!(words >> step.notches)) fail("expected a number of notches");
    } else if (command == "key") {
      step.kind = ScriptStep::Kind::Key;
      std::string character;
      if (!(words >> character) || character.size() != 1) fail("expected one character");
      step.character = static_cast<char32_t>(character[0]);
    } else if (command == "screenshot") {
      step.kind = ScriptStep::Kind::Screenshot;
      std::string path;
      if (!(words >> path)) fail("expected a file");
      step.path = path;
      if (step.path.is_relative()) step.path = file.parent_path() / step.path;
    } else if (command == "quit") {
      step.kind = ScriptStep::Kind::Quit;
    } else {
      fail("unknown (wait_frames, wait_settled, wait_scans, drag, scroll, key, screenshot, quit)");
    }
    steps.push_back(step);
  }
  return steps;
}

}  // namespace echoslice::viewer
