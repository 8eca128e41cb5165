// A survey with bad scans among good ones: each bad scan is reported with its file and
// field (and line where the header has one), skipped and counted; the good ones load.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "echoslice/io/survey/survey_reader.hpp"
#include "fixtures/temp_dir.hpp"
#include "reference/oiio_bitmaps.hpp"

namespace echoslice::io {
namespace {

using echoslice::testing::TempDir;
using echoslice::testing::write_file;
using echoslice::testing::write_grey_u8;
using ::testing::AllOf;
using ::testing::Contains;
using ::testing::ElementsAre;
using ::testing::HasSubstr;

constexpr const char* kIdentityPose =
    "pose = [1, 0, 0, 0,  0, 1, 0, 0,  0, 0, 1, 0,  0, 0, 0, 1]\n";

void write_survey_toml(const TempDir& dir, const std::string& geometry) {
  std::filesystem::create_directories(dir / "scans");
  write_file(dir / "survey.toml", "name = \"partly broken\"\n" + geometry);
}

const std::string kFanGeometry =
    "[geometry]\ntype = \"fan\"\nangle_start_deg = -70.0\nangle_stop_deg = 70.0\n"
    "range_start_m = 0.0\nrange_stop_m = 100.0\n";

void write_good_scan(const TempDir& dir, const std::string& stem, double timestamp) {
  write_grey_u8(dir / ("scans/" + stem + ".png"), 45, 10);
  write_file(dir / ("scans/" + stem + ".toml"),
             "timestamp = " + std::to_string(timestamp) + "\n" + kIdentityPose);
}

TEST(PartialFailure, ReportsFileAndFieldForEachBadScanAndLoadsTheGoodOnes) {
  TempDir dir;
  write_survey_toml(dir, kFanGeometry);
  write_good_scan(dir, "000000", 10.0);
  // 1: bitmap without a header.
  write_grey_u8(dir / "scans/000001.png", 45, 10);
  // 2: NaN in the pose, on line 2 of its header.
  write_grey_u8(dir / "scans/000002.png", 45, 10);
  write_file(dir / "scans/000002.toml",
             "timestamp = 12.0\npose = [1, 0, 0, nan,  0, 1, 0, 0,  0, 0, 1, 0,  0, 0, 0, 1]\n");
  // 3: the header says 50 beams wide, the bitmap is 45.
  write_grey_u8(dir / "scans/000003.png", 45, 10);
  write_file(dir / "scans/000003.toml",
             std::string("timestamp = 13.0\n") + kIdentityPose + "width = 50\n");
  write_good_scan(dir, "000004", 14.0);
  // 5: not TOML at all.
  write_grey_u8(dir / "scans/000005.png", 45, 10);
  write_file(dir / "scans/000005.toml", "timestamp = = 15\n");
  // 6: header without a bitmap.
  write_file(dir / "scans/000006.toml", std::string("timestamp = 16.0\n") + kIdentityPose);
  // 7: valid, but earlier than scan 4.
  write_good_scan(dir, "000007", 13.5);
  // 8: a per-beam angle list that contradicts the bitmap width.
  write_grey_u8(dir / "scans/000008.png", 45, 10);
  write_file(dir / "scans/000008.toml",
             std::string("timestamp = 18.0\n") + kIdentityPose +
                 "[geometry]\ntype = \"fan\"\nbeam_angles_deg = [-10.0, 0.0, 10.0]\n"
                 "range_stop_m = 50.0\n");
  write_good_scan(dir, "000009", 19.0);
  write_file(dir / "scans/notes.txt", "operator notes");

  auto survey = load_survey(dir.path());
  ASSERT_TRUE(survey.ok()) << survey.error().message;
  ASSERT_EQ(survey->scans.size(), 3u);
  EXPECT_EQ(survey->scans[0].timestamp_s, 10.0);
  EXPECT_EQ(survey->scans[1].timestamp_s, 14.0);
  EXPECT_EQ(survey->scans[2].timestamp_s, 19.0);
  EXPECT_EQ(survey->skipped, 7u);

  const std::string scans = (dir / "scans").string();
  ASSERT_EQ(survey->problems.size(), 7u);
  EXPECT_EQ(survey->problems[0],
            scans + "/000001.png: no header 000001.toml beside it (every bitmap needs one)");
  EXPECT_EQ(survey->problems[1], scans + "/000002.toml:2: pose[3] is nan (must be finite)");
  EXPECT_EQ(survey->problems[2],
            scans + "/000003.toml:3: width is 50 but the bitmap 000003.png is 45 pixels wide");
  EXPECT_THAT(survey->problems[3], AllOf(HasSubstr(scans + "/000005.toml:1: not valid TOML")));
  EXPECT_EQ(survey->problems[4],
            scans + "/000006.toml: no bitmap 000006.png, .tif or .exr beside it");
  EXPECT_THAT(survey->problems[5],
              HasSubstr(scans + "/000007.toml: timestamp 13.5 s of scan 7 is not later than "
                                "14 s of the newest accepted scan 4"));
  EXPECT_EQ(survey->problems[6],
            scans +
                "/000008.toml:5: geometry.beam_angles_deg lists 3 beams but the image is 45 "
                "columns wide (one angle per column)");
  EXPECT_THAT(survey->warnings, Contains(HasSubstr("notes.txt: ignored")));
}

TEST(PartialFailure, BadInheritedGeometryIsReportedAtItsLineInSurveyToml) {
  TempDir dir;
  write_survey_toml(dir,
                    "[geometry]\ntype = \"fan\"\nangle_start_deg = -95.0\nangle_stop_deg = 70.0\n"
                    "range_stop_m = 100.0\n");
  write_good_scan(dir, "000000", 1.0);
  auto survey = load_survey(dir.path());
  ASSERT_TRUE(survey.ok());
  EXPECT_TRUE(survey->scans.empty());
  EXPECT_THAT(survey->problems,
              ElementsAre((dir / "survey.toml").string() +
                          ":4: geometry.angle_start_deg is -95 (must lie in (-90, 90) degrees)"));
}

TEST(PartialFailure, MissingFieldsAndWrongTypesNameTheField) {
  TempDir dir;
  write_survey_toml(dir, kFanGeometry);
  write_grey_u8(dir / "scans/000000.png", 45, 10);
  write_file(dir / "scans/000000.toml", kIdentityPose);
  write_grey_u8(dir / "scans/000001.png", 45, 10);
  write_file(dir / "scans/000001.toml", "timestamp = \"noon\"\n" + std::string(kIdentityPose));
  write_grey_u8(dir / "scans/000002.png", 45, 10);
  write_file(dir / "scans/000002.toml", "timestamp = 3.0\npose = [1, 0, 0]\n");
  write_grey_u8(dir / "scans/000003.png", 45, 10);
  write_file(dir / "scans/000003.toml",
             std::string("timestamp = 4.0\n") + kIdentityPose + "[geometry]\ntype = \"polar\"\n");
  auto survey = load_survey(dir.path());
  ASSERT_TRUE(survey.ok());
  ASSERT_EQ(survey->problems.size(), 4u);
  EXPECT_THAT(survey->problems[0], HasSubstr("000000.toml: timestamp is missing"));
  EXPECT_THAT(survey->problems[1],
              HasSubstr("000001.toml:1: timestamp is a string (must be a number of seconds)"));
  EXPECT_THAT(survey->problems[2],
              HasSubstr("000002.toml:2: pose has 3 elements (must be 16 numbers, row-major)"));
  EXPECT_THAT(survey->problems[3],
              HasSubstr("000003.toml:4: geometry.type is \"polar\" (must be \"cartesian\" or "
                        "\"fan\")"));
}

TEST(PartialFailure, UnknownHeaderKeysWarnButLoad) {
  TempDir dir;
  write_survey_toml(dir, kFanGeometry);
  write_grey_u8(dir / "scans/000000.png", 45, 10);
  write_file(dir / "scans/000000.toml",
             std::string("timestamp = 1.0\n") + kIdentityPose + "gain_db = 12\n");
  auto survey = load_survey(dir.path());
  ASSERT_TRUE(survey.ok());
  EXPECT_EQ(survey->scans.size(), 1u);
  EXPECT_THAT(survey->warnings, Contains(HasSubstr("000000.toml:3: unknown key 'gain_db'")));
}

TEST(PartialFailure, UnusableSurveyDirectoryIsAnError) {
  TempDir dir;
  auto missing = load_survey(dir / "nowhere");
  ASSERT_FALSE(missing.ok());
  EXPECT_THAT(missing.error().message, HasSubstr("nowhere: not a directory"));
  auto no_manifest = load_survey(dir.path());
  ASSERT_FALSE(no_manifest.ok());
  EXPECT_THAT(no_manifest.error().message, HasSubstr("survey.toml: no such file"));
}

}  // namespace
}  // namespace echoslice::io

namespace echoslice::io {
namespace {

// toml++ gives no double for an integer beyond 2^53; the reader threw bad_optional_access
// (found by fuzz_daemon_config in the configuration's number reader, which this shares). The
// integer is taken as the nearest double, here the translation of a valid pose.
TEST(PartialFailure, AnIntegerBeyondWhatADoubleHoldsExactlyIsTakenNotThrown) {
  TempDir dir;
  write_survey_toml(dir, kFanGeometry);
  write_grey_u8(dir / "scans/000000.png", 45, 10);
  write_file(dir / "scans/000000.toml",
             "timestamp = 9007199254740993\n"
             "pose = [1, 0, 0, 9007199254740993,  0, 1, 0, 0,  0, 0, 1, 0,  0, 0, 0, 1]\n");
  auto survey = load_survey(dir.path());
  ASSERT_TRUE(survey.ok()) << survey.error().message;
  ASSERT_EQ(survey->scans.size(), 1u) << ::testing::PrintToString(survey->problems);
  EXPECT_EQ(survey->scans[0].timestamp_s, 9007199254740992.0);
  EXPECT_EQ(survey->scans[0].pose[3][0], 9007199254740992.0);
}

}  // namespace
}  // namespace echoslice::io
