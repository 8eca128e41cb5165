// The echoslice executable on the real recordings in ../shared/data: info, convert and render
// take PLUS sequences and KMALL pairs directly.

#include <algorithm>
#include <cstdint>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "echoslice/io/core/rgba_image.hpp"
#include "fixtures/shared_data.hpp"
#include "fixtures/temp_dir.hpp"
#include "process/run_command.hpp"

namespace {

using echoslice::testing::quoted;
using echoslice::testing::read_file;
using echoslice::testing::run_command;
using echoslice::testing::shared_data_dir;
using echoslice::testing::TempDir;
using echoslice::testing::write_file;
using ::testing::HasSubstr;

std::string echoslice_cli(const std::string& arguments) {
  return quoted(ECHOSLICE_CLI_PATH) + " " + arguments;
}

std::string data(const std::string& relative) {
  return quoted((shared_data_dir() / relative).string());
}

const std::string kNwire = "ultrasound/NwirePhantomFreehand.igs.mha";
const std::string kNwireXml =
    "ultrasound/PlusDeviceSet_NwirePhantomFreehand_vtkVolumeReconstructorTest2.xml";
const std::string kSpine = "ultrasound/SpinePhantomFreehand.igs.mha";
const std::string kSpineXml = "ultrasound/PlusDeviceSet_SpinePhantomFreehandReconstructionOnly.xml";
const std::string kEm2040 = "sonar/kmall/em2040-tampa-bay.kmall";

struct ImageStats {
  std::size_t lit = 0;        // pixels brighter than the black background
  std::size_t most_runs = 0;  // the most separate lit stretches on one row
  std::size_t lit_rows = 0;
  std::size_t lit_columns = 0;
};

ImageStats stats_of(const echoslice::io::RgbaImage& image) {
  ImageStats s;
  for (std::uint32_t y = 0; y < image.height; ++y) {
    std::size_t runs = 0;
    bool in_run = false;
    bool any = false;
    for (std::uint32_t x = 0; x < image.width; ++x) {
      const std::uint8_t* p = image.at(x, y);
      const bool lit = p[0] + p[1] + p[2] > 3 * 24;
      s.lit += lit ? 1 : 0;
      any = any || lit;
      if (lit && !in_run) ++runs;
      in_run = lit;
    }
    s.most_runs = std::max(s.most_runs, runs);
    s.lit_rows += any ? 1 : 0;
  }
  for (std::uint32_t x = 0; x < image.width; ++x) {
    bool any = false;
    for (std::uint32_t y = 0; y < image.height && !any; ++y) {
      const std::uint8_t* p = image.at(x, y);
      any = p[0] + p[1] + p[2] > 3 * 24;
    }
    s.lit_columns += any ? 1 : 0;
  }
  return s;
}

ImageStats render_and_measure(const TempDir& dir, const std::string& arguments,
                              const std::string& expect_in_output) {
  const auto image_path = dir / "image.png";
  const auto render =
      run_command(echoslice_cli("render " + arguments + " -o " + quoted(image_path.string()) +
                                " --width 160 --height 90 --background 0,0,0"));
  EXPECT_EQ(render.exit_status, 0) << render.output;
  EXPECT_THAT(render.output, HasSubstr(expect_in_output));
  const auto image = echoslice::io::read_image(image_path);
  EXPECT_TRUE(image.ok()) << (image.ok() ? "" : image.error().message);
  if (!image.ok()) return {};
  EXPECT_EQ(image->width, 160u);
  const ImageStats s = stats_of(image.value());
  std::fprintf(stderr, "%s: lit %zu, rows %zu, most runs %zu\n", arguments.c_str(), s.lit,
               s.lit_rows, s.most_runs);
  return s;
}

TEST(RecordingCli, RenderNwirePhantomShowsSeparateWires) {
  ECHOSLICE_REQUIRE_SHARED_DATA(kNwire);
  TempDir dir;
  const ImageStats s = render_and_measure(dir, data(kNwire) + " --calibration " + data(kNwireXml),
                                          "rendered 97 scans (0 skipped)");
  EXPECT_GT(s.lit, 60u);
  EXPECT_LT(s.lit, 160u * 90u / 4);  // thin wires in a dark phantom, not a filled block
  EXPECT_GE(s.most_runs, 4u);        // the vertical wires side by side, apart
}

TEST(RecordingCli, RenderSpinePhantomShowsTheSweep) {
  ECHOSLICE_REQUIRE_SHARED_DATA(kSpine);
  TempDir dir;
  const ImageStats s = render_and_measure(dir, data(kSpine) + " --calibration " + data(kSpineXml),
                                          "rendered 21 scans (0 skipped)");
  EXPECT_GT(s.lit, 300u);
  EXPECT_GT(s.lit_rows, 15u);
  EXPECT_LT(s.lit, 160u * 90u / 2);
}

TEST(RecordingCli, RenderEm2040WaterColumnShowsTheSeabed) {
  ECHOSLICE_REQUIRE_SHARED_DATA(kEm2040);
  TempDir dir;
  const ImageStats s = render_and_measure(dir, data(kEm2040), "rendered 6 scans (0 skipped)");
  // The seabed echo across the swath is the strongest structure: six pings over 0.4 m of
  // track, seen face-on, a line across most of the view (one to three pixels thick at this
  // size), not a filled block.
  EXPECT_GT(s.lit, 160u * 6 / 10);
  EXPECT_GE(s.lit_columns, 160u * 6 / 10);
  EXPECT_LT(s.lit, 160u * 90u / 8);
}

TEST(RecordingCli, InfoReportsKmallAndPlusRecordings) {
  ECHOSLICE_REQUIRE_SHARED_DATA(kEm2040);
  const auto kmall = run_command(echoslice_cli("info " + data(kEm2040)));
  ASSERT_EQ(kmall.exit_status, 0) << kmall.output;
  EXPECT_THAT(kmall.output, HasSubstr("(kmall)"));
  EXPECT_THAT(kmall.output, HasSubstr("6 scans loaded, 0 skipped"));
  EXPECT_THAT(kmall.output, HasSubstr("fan: 256 listed beams over -45.234° to 45.234°"));
  // What the intensities are: KMALL water column is amplitude in dB over --db-range.
  EXPECT_THAT(kmall.output,
              HasSubstr("data:         sonar, amplitude in dB: intensity 0 to 1 is -40 to 20 dB"));
  // The sounder's own bottom: 1423 of 1536 beams by a walk of the #MWC datagrams apart from
  // the reader (kmall_reader_test.cpp); none in a PLUS sweep.
  EXPECT_THAT(kmall.output,
              HasSubstr("bottom:       the sounder's, on 1423 of 1536 beams (6 scans)"));
  const auto plus =
      run_command(echoslice_cli("info " + data(kSpine) + " --calibration " + data(kSpineXml)));
  ASSERT_EQ(plus.exit_status, 0) << plus.output;
  EXPECT_THAT(plus.output, HasSubstr("21 scans loaded, 0 skipped"));
  EXPECT_THAT(plus.output, HasSubstr("image size:   820 × 616 pixels (21 scans)"));
  EXPECT_THAT(plus.output, HasSubstr("data:         ultrasound, intensity without a unit (21"));
  EXPECT_THAT(plus.output, ::testing::Not(HasSubstr("bottom:")));
  const auto bad_range = run_command(echoslice_cli("info " + data(kEm2040) + " --db-range 5,1"));
  EXPECT_EQ(bad_range.exit_status, 2);
  EXPECT_THAT(bad_range.output, HasSubstr("--db-range"));
}

TEST(RecordingCli, InfoOnATruncatedSequenceNamesTheByteAndKeepsTheFramesBefore) {
  ECHOSLICE_REQUIRE_SHARED_DATA(kSpine);
  TempDir dir;
  std::string bytes = read_file(shared_data_dir() / kSpine);
  bytes.resize(bytes.size() / 3);
  write_file(dir / "cut.mha", bytes);
  const auto info = run_command(echoslice_cli("info " + quoted((dir / "cut.mha").string()) +
                                              " --calibration " + data(kSpineXml)));
  EXPECT_EQ(info.exit_status, 1) << info.output;
  EXPECT_THAT(info.output, HasSubstr("cut.mha: truncated at byte " + std::to_string(bytes.size())));
  EXPECT_THAT(info.output, ::testing::ContainsRegex("[1-9] scans loaded, [0-9]+ skipped"));
}

TEST(RecordingCli, ConvertWritesASurveyThatReadsBackTheSame) {
  ECHOSLICE_REQUIRE_SHARED_DATA(kEm2040);
  TempDir dir;
  const std::string survey = quoted((dir / "em2040").string());
  const auto convert = run_command(echoslice_cli("convert " + data(kEm2040) + " -o " + survey));
  ASSERT_EQ(convert.exit_status, 0) << convert.output;
  EXPECT_THAT(convert.output, HasSubstr("6 scans written, 0 skipped"));
  const auto info = run_command(echoslice_cli("info " + survey));
  ASSERT_EQ(info.exit_status, 0) << info.output;
  EXPECT_THAT(info.output, HasSubstr("6 scans loaded, 0 skipped"));
  EXPECT_THAT(info.output, HasSubstr("fan: 256 listed beams over -45.234° to 45.234°"));
  EXPECT_THAT(info.output, HasSubstr("256 × 378 pixels (6 scans)"));
  const auto again = run_command(echoslice_cli("convert " + data(kEm2040) + " -o " + survey));
  EXPECT_EQ(again.exit_status, 1);
  EXPECT_THAT(again.output, HasSubstr("exists and is not empty"));
}

TEST(RecordingCli, ConvertKeepsTheRecordingsMetadataWithTheDbRangeItWasReadWith) {
  ECHOSLICE_REQUIRE_SHARED_DATA(kEm2040);
  TempDir dir;
  const auto sonar = run_command(echoslice_cli(
      "convert " + data(kEm2040) + " --db-range -60,0 -o " + quoted((dir / "em2040").string())));
  ASSERT_EQ(sonar.exit_status, 0) << sonar.output;
  EXPECT_THAT(read_file(dir / "em2040/survey.toml"),
              HasSubstr("[metadata]\nmodality = \"sonar\"\ndb_quantity = \"amplitude\"\n"
                        "db_range = [-60.0, 0.0]"));
}

}  // namespace
