// The viewer's script (its test hook): the steps read, and errors naming file and line.

#include "echoslice/viewer/viewer_script.hpp"

#include <fstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "fixtures/temp_dir.hpp"

namespace echoslice::viewer {
namespace {

using ::testing::HasSubstr;

std::filesystem::path write(const testing::TempDir& dir, const std::string& text) {
  const auto file = dir / "script.txt";
  std::ofstream(file) << text;
  return file;
}

TEST(ViewerScript, ReadsEveryStep) {
  testing::TempDir dir;
  const auto steps = read_viewer_script(write(dir,
                                              "# a comment\n\nwait_scans 60\nwait_settled\n"
                                              "drag right 1 2 30 40 shift\nscroll -2\nkey o\n"
                                              "screenshot a.png\nwait_frames 3\nquit\n"));
  ASSERT_EQ(steps.size(), 8u);
  EXPECT_EQ(steps[0].kind, ScriptStep::Kind::WaitScans);
  EXPECT_EQ(steps[0].count, 60);
  EXPECT_EQ(steps[0].line, 3);
  EXPECT_EQ(steps[2].kind, ScriptStep::Kind::Drag);
  EXPECT_EQ(steps[2].button, 1);
  EXPECT_EQ(steps[2].y1, 40.0);
  EXPECT_TRUE(steps[2].shift);
  EXPECT_EQ(steps[3].notches, -2.0);
  EXPECT_EQ(steps[4].character, U'o');
  EXPECT_EQ(steps[5].path, dir / "a.png");  // relative to the script
  EXPECT_EQ(steps[6].count, 3);
  EXPECT_EQ(steps[7].kind, ScriptStep::Kind::Quit);
}

TEST(ViewerScript, ErrorsNameFileLineAndWhatIsAccepted) {
  testing::TempDir dir;
  const auto fails_with = [&](const std::string& text, const std::string& message) {
    try {
      read_viewer_script(write(dir, text));
      ADD_FAILURE() << "accepted: " << text;
    } catch (const std::runtime_error& error) {
      EXPECT_THAT(error.what(), HasSubstr(message)) << text;
    }
  };
  fails_with("quit\nfly 3\n", "script.txt:2: fly: unknown (wait_frames");
  fails_with("drag up 1 2 3 4\n", ":1: drag: button \"up\" is not left, right or middle");
  fails_with("drag left 1 2 3\n", "expected BUTTON X0 Y0 X1 Y1 [shift]");
  fails_with("wait_frames 0\n", "expected a count of frames");
  fails_with("key ab\n", "expected one character");
  EXPECT_THROW(read_viewer_script(dir / "missing.txt"), std::runtime_error);
}

}  // namespace
}  // namespace echoslice::viewer
