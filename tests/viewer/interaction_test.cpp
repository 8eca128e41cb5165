// The viewer's input → commands, without a window: what a drag, a wheel and a key send, that
// moves are coalesced, and a drag sends camera moves only (the daemon's frame-time budget
// degrades the frames while it moves).

#include "echoslice/viewer/interaction.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace echoslice::viewer {
namespace {

using nlohmann::json;
using render::InputEvent;

const render::PresentedRect kFrame{0.0, 0.0, 400.0, 200.0};

InputEvent button(int which, bool pressed, double x, double y, bool shift = false) {
  InputEvent e;
  e.kind = InputEvent::Kind::Button;
  e.button = which;
  e.pressed = pressed;
  e.x = x;
  e.y = y;
  e.shift = shift;
  return e;
}

InputEvent move(double x, double y) {
  InputEvent e;
  e.kind = InputEvent::Kind::Move;
  e.x = x;
  e.y = y;
  return e;
}

InputEvent character(char32_t c) {
  InputEvent e;
  e.kind = InputEvent::Kind::Character;
  e.codepoint = c;
  return e;
}

std::vector<json> parsed(const Actions& actions) {
  std::vector<json> commands;
  for (const std::string& c : actions.commands) commands.push_back(json::parse(c));
  return commands;
}

TEST(Interaction, ADragOrbitsOnceAFlushAndLeavesTheQualityToTheBudget) {
  Interaction interaction;
  interaction.adopt(
      R"({"render.planes": null, "render.sample_spacing": 0.25, "shadow.buffer_divisor": 2})");
  interaction.handle(button(0, true, 100, 100), kFrame);
  // Forty cursor moves before the next displayed frame: one orbit command for all of them.
  for (int i = 1; i <= 40; ++i) interaction.handle(move(100 + i, 100 - i / 2.0), kFrame);
  auto commands = parsed(interaction.flush());
  ASSERT_EQ(commands.size(), 1u) << "a drag moves the camera and sets nothing";
  // 40 px right at 0.4°/px: the eye 16° the other way round (the scene follows the cursor);
  // 20 px up: 8° lower.
  EXPECT_DOUBLE_EQ(commands[0]["camera"]["orbit_deg"][0].get<double>(), -16.0);
  EXPECT_DOUBLE_EQ(commands[0]["camera"]["orbit_deg"][1].get<double>(), -8.0);
  EXPECT_TRUE(interaction.dragging());
  EXPECT_TRUE(interaction.flush().commands.empty());  // no move, nothing to send

  interaction.handle(move(150, 60), kFrame);
  interaction.handle(button(0, false, 150, 60), kFrame);
  commands = parsed(interaction.flush());
  ASSERT_EQ(commands.size(), 1u);
  EXPECT_DOUBLE_EQ(commands[0]["camera"]["orbit_deg"][0].get<double>(), -4.0);
  EXPECT_FALSE(interaction.dragging());
  EXPECT_TRUE(interaction.flush().commands.empty());
}

TEST(Interaction, ARightDragPansByFractionsOfTheFrameAndTheWheelZooms) {
  Interaction interaction;
  interaction.handle(button(1, true, 200, 100), kFrame);
  interaction.handle(move(250, 80), kFrame);
  InputEvent wheel;
  wheel.kind = InputEvent::Kind::Scroll;
  wheel.scroll = 2.0;
  interaction.handle(wheel, kFrame);
  const auto commands = parsed(interaction.flush());
  ASSERT_EQ(commands.size(), 1u);
  // 50 px right of a 200 px high frame: the camera a quarter view left; 20 px up: 0.1 down.
  EXPECT_DOUBLE_EQ(commands[0]["camera"]["pan"][0].get<double>(), -0.25);
  EXPECT_DOUBLE_EQ(commands[0]["camera"]["pan"][1].get<double>(), -0.1);
  EXPECT_NEAR(commands[0]["camera"]["zoom"].get<double>(), 1.15 * 1.15, 1e-12);
  interaction.handle(button(1, false, 250, 80), kFrame);
  EXPECT_TRUE(interaction.flush().commands.empty());
}

TEST(Interaction, AShiftDragMovesTheLightWithinWhatTheApertureAllows) {
  Interaction interaction;
  interaction.adopt(R"({"light.tilt": 25, "light.azimuth": 12, "light.aperture": 10})");
  interaction.handle(button(0, true, 100, 100, true), kFrame);
  interaction.handle(move(200, 100 - 1000), kFrame);  // far up: the tilt clamps
  const auto commands = parsed(interaction.flush());
  ASSERT_EQ(commands.size(), 1u);
  EXPECT_DOUBLE_EQ(commands[0]["set"]["light.azimuth"].get<double>(), 12.0 + 100 * 0.3);
  EXPECT_DOUBLE_EQ(commands[0]["set"]["light.tilt"].get<double>(), 79.0);  // 89° − aperture
  EXPECT_FALSE(commands[0].contains("camera"));
  EXPECT_DOUBLE_EQ(interaction.state().light_tilt_deg, 79.0);
}

// Threshold browsing (Paper D): ] and [ move the outline threshold, not the transfer
// function's; from the value the data decided where the controls say "auto" (/status "view"),
// clamped to [0, 1].
TEST(Interaction, BracketsBrowseTheOutlineThresholdFromTheOneInForce) {
  Interaction interaction;
  interaction.adopt(R"({"outline.threshold": "auto", "render.threshold": 0.2})");
  EXPECT_DOUBLE_EQ(interaction.state().outline_threshold, 0.75) << "unknown until a frame says";
  interaction.adopt_view(R"({"outline_threshold": 0.4444, "near_field_m": 6.6})");
  for (char32_t c : {U']', U']', U'['}) interaction.handle(character(c), kFrame);
  const auto commands = parsed(interaction.flush());
  ASSERT_EQ(commands.size(), 3u);
  EXPECT_NEAR(commands[0]["set"]["outline.threshold"].get<double>(), 0.4944, 1e-12);
  EXPECT_NEAR(commands[1]["set"]["outline.threshold"].get<double>(), 0.5444, 1e-12);
  EXPECT_NEAR(commands[2]["set"]["outline.threshold"].get<double>(), 0.4944, 1e-12);
  EXPECT_DOUBLE_EQ(interaction.state().threshold, 0.2) << "the transfer function's is untouched";
  interaction.adopt(R"({"outline.threshold": 0.98})");
  interaction.handle(character(U']'), kFrame);
  EXPECT_DOUBLE_EQ(parsed(interaction.flush())[0]["set"]["outline.threshold"].get<double>(), 1.0);
  EXPECT_THAT(Interaction::shortcuts(), ::testing::HasSubstr("outline threshold up/down"));
}

TEST(Interaction, ShortcutsToggleWhatTheStateSaysAndAskForScreenshotsAndQuitting) {
  Interaction interaction;
  interaction.adopt(R"({"outline.enabled": false, "light.enabled": true, "render.threshold": 0.5,
                        "render.transfer_function": "schools"})");
  for (char32_t c : {U'o', U'h', U'+', U't', U'g', U's'}) interaction.handle(character(c), kFrame);
  const Actions actions = interaction.flush();
  const auto commands = parsed(actions);
  ASSERT_EQ(commands.size(), 5u);
  EXPECT_EQ(commands[0]["set"]["outline.enabled"], true);
  EXPECT_EQ(commands[1]["set"]["light.enabled"], false);
  EXPECT_NEAR(commands[2]["set"]["render.threshold"].get<double>(), 0.55, 1e-12);
  EXPECT_EQ(commands[3]["set"]["render.transfer_function"], "ultrasound");  // after schools
  EXPECT_EQ(commands[4]["set"]["measures.grid"], true);
  EXPECT_TRUE(actions.screenshot);
  EXPECT_FALSE(actions.quit);
  interaction.handle(character(U'q'), kFrame);
  EXPECT_TRUE(interaction.flush().quit);
  EXPECT_THAT(Interaction::shortcuts(), ::testing::HasSubstr("shift + drag"));
}

}  // namespace
}  // namespace echoslice::viewer
