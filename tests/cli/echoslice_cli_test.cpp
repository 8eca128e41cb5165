// The echoslice executable as a user runs it: synth then info, a malformed survey, --help,
// and argument errors.

#include <fstream>
#include <regex>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "echoslice/io/core/rgba_image.hpp"
#include "fixtures/temp_dir.hpp"
#include "process/run_command.hpp"

namespace {

using echoslice::testing::quoted;
using echoslice::testing::read_file;
using echoslice::testing::run_command;
using echoslice::testing::TempDir;
using echoslice::testing::write_file;
using ::testing::HasSubstr;

std::string echoslice_cli(const std::string& arguments) {
  return quoted(ECHOSLICE_CLI_PATH) + " " + arguments;
}

TEST(EchosliceCli, SynthThenInfoReports64ScansWithAPlausibleBoundingBox) {
  TempDir dir;
  const std::string survey = quoted((dir / "s").string());
  const auto synth = run_command(echoslice_cli("synth " + survey + " --pings 64"));
  ASSERT_EQ(synth.exit_status, 0) << synth.output;
  EXPECT_THAT(synth.output, HasSubstr("wrote 64 sonar scans"));

  const auto info = run_command(echoslice_cli("info " + survey));
  ASSERT_EQ(info.exit_status, 0) << info.output;
  EXPECT_THAT(info.output, HasSubstr("64 scans loaded, 0 skipped"));
  EXPECT_THAT(info.output, HasSubstr("fan: 45 uniform beams over -70° to 70°, range 0 to 100 m"));
  EXPECT_THAT(info.output, HasSubstr("warnings:     none"));

  const auto json_run = run_command(echoslice_cli("info --json " + survey + " 2>/dev/null"));
  ASSERT_EQ(json_run.exit_status, 0) << json_run.output;
  const auto report = nlohmann::json::parse(json_run.output.substr(json_run.output.find('{')));
  EXPECT_EQ(report["scans"], 64);
  const double rate = report["mean_rate_hz"];
  EXPECT_GE(rate, 1.0);
  EXPECT_LE(rate, 2.0);
  // A 100 m fan over 140° from a transducer 6 m deep, along a track of ~100–170 m:
  // the box reaches ~34–106 m deep and spans the swath (±94 m) plus the track.
  const auto& min = report["world_bounds_m"]["min"];
  const auto& max = report["world_bounds_m"]["max"];
  EXPECT_GT(double(max[2]), -7.0);
  EXPECT_LT(double(max[2]), -5.0);
  EXPECT_GT(double(min[2]), -110.0);
  EXPECT_LT(double(min[2]), -100.0);
  for (int k = 0; k < 2; ++k) {
    EXPECT_GT(double(max[k]) - double(min[k]), 180.0) << "axis " << k;
    EXPECT_LT(double(max[k]) - double(min[k]), 400.0) << "axis " << k;
  }
}

TEST(EchosliceCli, MalformedSurveyReportsFileAndFieldPerBadScanAndLoadsTheRest) {
  TempDir dir;
  const auto scans = dir / "s" / "scans";
  ASSERT_EQ(run_command(echoslice_cli("synth " + quoted((dir / "s").string()) + " --pings 8"))
                .exit_status,
            0);
  // 2: header gone. 3: NaN in the pose. 5: a bitmap narrower than its header says.
  std::filesystem::remove(scans / "000002.toml");
  std::string header = read_file(scans / "000003.toml");
  header = std::regex_replace(header, std::regex(R"(pose = \[\n  [^,]+,)"), "pose = [\n  nan,");
  write_file(scans / "000003.toml", header);
  const auto crop = run_command("oiiotool " + quoted((scans / "000005.png").string()) +
                                " --cut 40x256+0+0 -o " + quoted((scans / "000005.png").string()));
  ASSERT_EQ(crop.exit_status, 0) << crop.output;

  const auto info = run_command(echoslice_cli("info " + quoted((dir / "s").string())));
  EXPECT_EQ(info.exit_status, 1) << info.output;
  EXPECT_THAT(info.output, HasSubstr("5 scans loaded, 3 skipped"));
  EXPECT_THAT(info.output, HasSubstr("000002.png: no header 000002.toml beside it"));
  EXPECT_THAT(info.output, HasSubstr("000003.toml:5: pose[0] is nan (must be finite)"));
  EXPECT_THAT(info.output, HasSubstr("000005.toml:11: width is 45 but the bitmap 000005.png is "
                                     "40 pixels wide"));
}

TEST(EchosliceCli, HelpExplainsTheCommands) {
  const auto help = run_command(echoslice_cli("--help"));
  EXPECT_EQ(help.exit_status, 0);
  EXPECT_THAT(help.output, HasSubstr("synth"));
  EXPECT_THAT(help.output, HasSubstr("info"));
  const auto synth_help = run_command(echoslice_cli("synth --help"));
  EXPECT_EQ(synth_help.exit_status, 0);
  for (const char* option : {"--kind", "--pings", "--track", "--seed", "--width", "--height",
                             "--pixel-format", "--force"}) {
    EXPECT_THAT(synth_help.output, HasSubstr(option));
  }
}

TEST(EchosliceCli, ArgumentErrorsNameTheOptionAndWhatIsAccepted) {
  TempDir dir;
  const auto bad_track =
      run_command(echoslice_cli("synth " + quoted((dir / "s").string()) + " --track spiral"));
  EXPECT_NE(bad_track.exit_status, 0);
  EXPECT_THAT(bad_track.output, HasSubstr("--track"));
  EXPECT_THAT(bad_track.output, HasSubstr("spiral"));

  const auto no_input = run_command(echoslice_cli("info " + quoted((dir / "none").string())));
  EXPECT_EQ(no_input.exit_status, 2);
  EXPECT_THAT(no_input.output, HasSubstr("none: not a directory"));

  write_file(dir / "occupied.txt", "x");
  const auto occupied = run_command(echoslice_cli("synth " + quoted(dir.path().string())));
  EXPECT_EQ(occupied.exit_status, 1);
  EXPECT_THAT(occupied.output, HasSubstr("exists and is not empty"));
}

TEST(EchosliceCli, RenderWritesAnImageOfTheSurvey) {
  TempDir dir;
  const std::string survey = quoted((dir / "s").string());
  ASSERT_EQ(run_command(echoslice_cli("synth " + survey + " --pings 12 --height 64")).exit_status,
            0);
  const auto image_path = dir / "frame.png";
  const auto render =
      run_command(echoslice_cli("render " + survey + " -o " + quoted(image_path.string()) +
                                " --width 96 --height 64 --background 0,0,0.25"));
  ASSERT_EQ(render.exit_status, 0) << render.output;
  EXPECT_THAT(render.output, HasSubstr("rendered 12 scans (0 skipped)"));
  const auto image = echoslice::io::read_image(image_path);
  ASSERT_TRUE(image.ok()) << image.error().message;
  EXPECT_EQ(image->width, 96u);
  EXPECT_EQ(image->height, 64u);
  std::size_t volume = 0, background = 0;
  for (std::uint32_t y = 0; y < image->height; ++y) {
    for (std::uint32_t x = 0; x < image->width; ++x) {
      const std::uint8_t* p = image->at(x, y);
      const bool is_background = p[0] == 0 && p[1] == 0 && p[2] == 64;
      (is_background ? background : volume) += 1;
    }
  }
  EXPECT_GT(volume, 50u);        // the survey shows
  EXPECT_GT(background, 1000u);  // inside a frame of background
}

TEST(EchosliceCli, RenderFramesAsTheStreamGrowsAndSkipsBadScans) {
  TempDir dir;
  const std::string survey = quoted((dir / "s").string());
  ASSERT_EQ(run_command(echoslice_cli("synth " + survey + " --pings 7 --height 32")).exit_status,
            0);
  std::filesystem::remove(dir / "s/scans/000003.toml");
  const auto render =
      run_command(echoslice_cli("render " + survey + " -o " + quoted((dir / "frames").string()) +
                                " --frames 2 --width 32 --height 24"));
  ASSERT_EQ(render.exit_status, 0) << render.output;
  EXPECT_THAT(render.output, HasSubstr("skipped"));
  EXPECT_THAT(render.output, HasSubstr("000003.png: no header"));
  // 6 valid scans, a frame after every second one.
  EXPECT_TRUE(std::filesystem::exists(dir / "frames/frame_000002.png"));
  EXPECT_FALSE(std::filesystem::exists(dir / "frames/frame_000003.png"));
}

TEST(EchosliceCli, RenderReportsABadTransferFunctionByFileAndLine) {
  TempDir dir;
  const std::string survey = quoted((dir / "s").string());
  ASSERT_EQ(run_command(echoslice_cli("synth " + survey + " --pings 3 --height 16")).exit_status,
            0);
  write_file(dir / "tf.toml",
             "reference_spacing = 0.5\npoints = [[0.5, 0, 0, 0, 0],\n  [0.2, 1, 1, 1, 1]]\n");
  const auto render =
      run_command(echoslice_cli("render " + survey + " -o " + quoted((dir / "x.png").string()) +
                                " --transfer " + quoted((dir / "tf.toml").string())));
  EXPECT_EQ(render.exit_status, 1);
  EXPECT_THAT(render.output, HasSubstr("tf.toml:3: points[1] intensity 0.2 is not above"));
  const auto lonely = run_command(echoslice_cli("render " + survey + " -o x.png --fov 20"));
  EXPECT_NE(lonely.exit_status, 0);
  EXPECT_THAT(lonely.output, HasSubstr("need --eye and --target"));
}

TEST(EchosliceCli, RenderFlagsWinOverSetAndConfiguration) {
  TempDir dir;
  const std::string survey = quoted((dir / "s").string());
  ASSERT_EQ(run_command(echoslice_cli("synth " + survey + " --pings 3 --height 16")).exit_status,
            0);
  write_file(dir / "c.toml", "[render]\nwidth = 40\nheight = 30\n");
  const auto image_path = dir / "x.png";
  const auto render = run_command(
      echoslice_cli("render " + survey + " -o " + quoted(image_path.string()) + " --config " +
                    quoted((dir / "c.toml").string()) + " --set render.height=20 --width 24"));
  ASSERT_EQ(render.exit_status, 0) << render.output;
  const auto image = echoslice::io::read_image(image_path);
  ASSERT_TRUE(image.ok());
  EXPECT_EQ(image->width, 24u);   // the flag
  EXPECT_EQ(image->height, 20u);  // --set over the file
  const auto typo =
      run_command(echoslice_cli("render " + survey + " -o x.png --set render.widht=3"));
  EXPECT_EQ(typo.exit_status, 1);
  EXPECT_THAT(typo.output, HasSubstr("render.widht: unknown key"));
}

TEST(EchosliceCli, SynthUltrasoundWithOtherPixelFormats) {
  TempDir dir;
  const std::string survey = quoted((dir / "u").string());
  const auto synth = run_command(echoslice_cli("synth " + survey +
                                               " --kind ultrasound --pings 5 --pixel-format f32 "
                                               "--width 32 --height 24 --track loop"));
  ASSERT_EQ(synth.exit_status, 0) << synth.output;
  EXPECT_TRUE(std::filesystem::exists(dir / "u/scans/000004.exr"));
  const auto info = run_command(echoslice_cli("info " + survey));
  EXPECT_EQ(info.exit_status, 0) << info.output;
  EXPECT_THAT(info.output, HasSubstr("32 × 24 pixels (5 scans)"));
  EXPECT_THAT(info.output, HasSubstr("pixels:       f32 (5 scans)"));
}

}  // namespace
