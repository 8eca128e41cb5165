// The [metadata] table of survey.toml and scan headers (docs/formats.md, "Metadata"): written
// and read back exactly, survey.toml's inherited by headers without their own and replaced as a
// whole by a header's; hand-written tables read as the document says; bad values are errors
// naming file, line and key, unknown keys warnings. And the per-scan bottom beside them.

#include <array>
#include <bit>
#include <limits>

#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "echoslice/io/survey/survey_reader.hpp"
#include "echoslice/io/survey/survey_writer.hpp"
#include "fixtures/temp_dir.hpp"
#include "reference/oiio_bitmaps.hpp"
#include "reference/scan_factory.hpp"

namespace echoslice::io {
namespace {

using echoslice::testing::make_scan;
using echoslice::testing::read_file;
using echoslice::testing::TempDir;
using echoslice::testing::write_file;
using echoslice::testing::write_grey_u8;
using ::testing::AllOf;
using ::testing::Contains;
using ::testing::HasSubstr;
using ::testing::Not;

// Full-mantissa dB values, so that a rounded write shows.
const ScanMetadata kSurveySv{Modality::Sonar,
                             DbScale{DbQuantity::Sv, -90.12345678901234, -29.876543210987656}};

TEST(SurveyMetadata, WrittenAndReadBackExactlyInheritedOrPerScan) {
  TempDir dir;
  SurveyManifest manifest;
  manifest.name = "metadata";
  manifest.default_geometry = CartesianGeometry{{1e-3, 1e-3}, {0.0, 0.0}};
  manifest.default_metadata = kSurveySv;
  auto writer = SurveyWriter::create(dir / "survey", manifest);
  ASSERT_TRUE(writer.ok()) << writer.error().message;
  const std::vector<ScanMetadata> metadata = {
      kSurveySv,                             // as survey.toml says
      {Modality::Ultrasound, std::nullopt},  // no dB
      {},                                    // unknown: out of the survey's
      {Modality::Other, DbScale{DbQuantity::Ts, 3.5, -1.0 / 3.0}},
      {Modality::Sonar, DbScale{DbQuantity::Amplitude, -40.0, 20.0}}};
  for (std::size_t i = 0; i < metadata.size(); ++i) {
    Scan scan = make_scan(6, 4);
    scan.sequence = i;
    scan.timestamp_s = 10.0 + static_cast<double>(i);
    scan.geometry = *manifest.default_geometry;
    scan.metadata = metadata[i];
    ASSERT_TRUE(writer->write(scan).ok());
  }
  EXPECT_THAT(read_file(dir / "survey/survey.toml"),
              AllOf(HasSubstr("[metadata]\nmodality = \"sonar\"\ndb_quantity = \"Sv\"\n"),
                    HasSubstr("db_range = [-90.12345678901234, -29.876543210987656]")));
  // The header of a scan with the survey's metadata has none of its own.
  EXPECT_THAT(read_file(dir / "survey/scans/000000.toml"), Not(HasSubstr("[metadata]")));
  EXPECT_THAT(read_file(dir / "survey/scans/000001.toml"),
              AllOf(HasSubstr("[metadata]\nmodality = \"ultrasound\"\n"), Not(HasSubstr("db_"))));
  EXPECT_THAT(read_file(dir / "survey/scans/000002.toml"),
              HasSubstr("[metadata]\nmodality = \"unknown\"\n"));
  EXPECT_THAT(read_file(dir / "survey/scans/000003.toml"), HasSubstr("db_quantity = \"TS\""));

  auto loaded = load_survey(dir / "survey");
  ASSERT_TRUE(loaded.ok()) << loaded.error().message;
  EXPECT_THAT(loaded->problems, ::testing::IsEmpty());
  EXPECT_THAT(loaded->warnings, ::testing::IsEmpty());
  EXPECT_EQ(loaded->manifest.default_metadata, kSurveySv);
  ASSERT_EQ(loaded->scans.size(), metadata.size());
  for (std::size_t i = 0; i < metadata.size(); ++i) {
    EXPECT_EQ(loaded->scans[i].metadata, metadata[i]) << "scan " << i;
  }
}

TEST(SurveyMetadata, ASurveyWithoutMetadataWritesNoneAndReadsUnknown) {
  TempDir dir;
  SurveyManifest manifest;
  manifest.default_geometry = CartesianGeometry{{1e-3, 1e-3}, {0.0, 0.0}};
  auto writer = SurveyWriter::create(dir / "survey", manifest);
  ASSERT_TRUE(writer.ok());
  Scan scan = make_scan(6, 4);
  ASSERT_TRUE(writer->write(scan).ok());
  EXPECT_THAT(read_file(dir / "survey/survey.toml"), Not(HasSubstr("metadata")));
  EXPECT_THAT(read_file(dir / "survey/scans/000000.toml"), Not(HasSubstr("metadata")));
  auto loaded = load_survey(dir / "survey");
  ASSERT_TRUE(loaded.ok()) << loaded.error().message;
  EXPECT_FALSE(loaded->manifest.default_metadata.has_value());
  ASSERT_EQ(loaded->scans.size(), 1u);
  EXPECT_EQ(loaded->scans[0].metadata, ScanMetadata{});
}

constexpr const char* kIdentityPose =
    "pose = [1, 0, 0, 0,  0, 1, 0, 0,  0, 0, 1, 0,  0, 0, 0, 1]\n";

// survey.toml with a Cartesian geometry and `metadata` appended, and scans with the headers'
// extra text.
void write_survey(const TempDir& dir, const std::string& metadata,
                  const std::vector<std::string>& header_extras) {
  std::filesystem::create_directories(dir / "scans");
  write_file(dir / "survey.toml",
             "name = \"hand-written\"\n[geometry]\ntype = \"cartesian\"\nspacing = [0.001, "
             "0.001]\n" +
                 metadata);
  for (std::size_t i = 0; i < header_extras.size(); ++i) {
    const std::string stem = fmt::format("{:06}", i);
    write_grey_u8(dir / ("scans/" + stem + ".png"), 8, 6);
    write_file(dir / ("scans/" + stem + ".toml"),
               fmt::format("timestamp = {}\n", 10 + i) + kIdentityPose + header_extras[i]);
  }
}

TEST(SurveyMetadata, HandWrittenTablesReadAsTheDocumentSays) {
  TempDir dir;
  // Integers where reals belong; the quantity left out is amplitude.
  write_survey(dir, "[metadata]\nmodality = \"sonar\"\ndb_range = [-80, -20]\n",
               {"", "[metadata]\nmodality = \"ultrasound\"\n",
                "[metadata]\ndb_quantity = \"TS\"\ndb_range = [0.0, -60.5]\n"});
  auto loaded = load_survey(dir.path());
  ASSERT_TRUE(loaded.ok()) << loaded.error().message;
  EXPECT_THAT(loaded->problems, ::testing::IsEmpty());
  ASSERT_EQ(loaded->scans.size(), 3u);
  const ScanMetadata survey{Modality::Sonar, DbScale{DbQuantity::Amplitude, -80.0, -20.0}};
  EXPECT_EQ(loaded->manifest.default_metadata, survey);
  EXPECT_EQ(loaded->scans[0].metadata, survey);
  // A header's table replaces survey.toml's whole: no dB scale, no sonar.
  EXPECT_EQ(loaded->scans[1].metadata, (ScanMetadata{Modality::Ultrasound, std::nullopt}));
  EXPECT_EQ(loaded->scans[2].metadata,
            (ScanMetadata{Modality::Unknown, DbScale{DbQuantity::Ts, 0.0, -60.5}}));
  EXPECT_DOUBLE_EQ(loaded->scans[2].metadata.db->db(0.5), -30.25);
}

TEST(SurveyMetadata, BadValuesInAHeaderSkipThatScanNamingFileLineAndKey) {
  TempDir dir;
  write_survey(dir, "",
               {"",
                "[metadata]\nmodality = \"sonr\"\n",                        // 1
                "[metadata]\ndb_quantity = \"sv\"\ndb_range = [-1, 1]\n",   // 2
                "[metadata]\ndb_range = [-40, -40]\n",                      // 3
                "[metadata]\ndb_range = [-40, 0, 20]\n",                    // 4
                "[metadata]\ndb_quantity = \"Sv\"\n",                       // 5
                "metadata = \"sonar\"\n",                                   // 6
                "[metadata]\nmodality = 1\n",                               // 7
                "[metadata]\ndb_range = [-40, nan]\n",                      // 8
                "[metadata]\nmodality = \"other\"\ncolour = \"blue\"\n"});  // 9: a warning
  auto loaded = load_survey(dir.path());
  ASSERT_TRUE(loaded.ok()) << loaded.error().message;
  ASSERT_EQ(loaded->scans.size(), 2u);
  EXPECT_EQ(loaded->scans[1].metadata.modality, Modality::Other);
  const auto header = [&](int n) { return (dir / fmt::format("scans/{:06}.toml", n)).string(); };
  EXPECT_THAT(
      loaded->problems,
      ::testing::ElementsAre(
          header(1) + ":4: metadata.modality is \"sonr\" (must be \"sonar\", \"ultrasound\", "
                      "\"other\" or \"unknown\")",
          header(2) + ":4: metadata.db_quantity is \"sv\" (must be \"Sv\", \"TS\" or "
                      "\"amplitude\"; case matters)",
          header(3) + ":4: metadata.db_range is [-40, -40] (must be 2 finite, different "
                      "numbers: the dB of intensity 0 and of intensity 1)",
          AllOf(HasSubstr(header(4) + ":4: metadata.db_range has 3 elements")),
          header(5) + ":4: metadata.db_quantity needs metadata.db_range = [dB at intensity 0, "
                      "dB at intensity 1]",
          header(6) + ":3: metadata must be a table ([metadata])",
          header(7) + ":4: metadata.modality is an integer (must be a string: \"sonar\", "
                      "\"ultrasound\", \"other\" or \"unknown\")",
          HasSubstr(header(8) + ":4: metadata.db_range is [-40, nan]")));
  EXPECT_THAT(loaded->warnings,
              Contains(AllOf(HasSubstr(header(9) + ":5: unknown key 'colour' in [metadata]"),
                             HasSubstr("known keys: modality, db_quantity, db_range"))));
}

// The sounder's bottom per column: written as the shortest text of each float, read back bit
// for bit, NaN (no detection) included; a count other than the width, or a negative range,
// skips that scan naming its header and the key.
TEST(SurveyBottom, WrittenAndReadBackBitForBitWithNanForNone) {
  TempDir dir;
  SurveyManifest manifest;
  manifest.default_geometry = FanGeometry{-60.0, 60.0, {}, 0.0, 40.0};
  auto writer = SurveyWriter::create(dir / "survey", manifest);
  ASSERT_TRUE(writer.ok()) << writer.error().message;
  Scan scan = make_scan(4, 3);
  scan.geometry = *manifest.default_geometry;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  scan.bottom_range_m = {12.345678f, nan, 0.0f, 1.0f / 3.0f};
  ASSERT_TRUE(writer->write(scan).ok());
  scan.sequence = 1;
  scan.timestamp_s += 1.0;
  scan.bottom_range_m.clear();  // none given
  ASSERT_TRUE(writer->write(scan).ok());
  EXPECT_THAT(read_file(dir / "survey/scans/000000.toml"),
              HasSubstr("bottom_range_m = [12.345678, nan, 0.0, 0.33333334]"));
  EXPECT_THAT(read_file(dir / "survey/scans/000001.toml"), Not(HasSubstr("bottom_range_m")));
  auto loaded = load_survey(dir / "survey");
  ASSERT_TRUE(loaded.ok()) << loaded.error().message;
  EXPECT_THAT(loaded->problems, ::testing::IsEmpty());
  ASSERT_EQ(loaded->scans.size(), 2u);
  const std::vector<float>& read = loaded->scans[0].bottom_range_m;
  ASSERT_EQ(read.size(), 4u);
  for (std::size_t c = 0; c < 4; ++c) {
    EXPECT_EQ(std::bit_cast<std::uint32_t>(read[c]),
              std::bit_cast<std::uint32_t>(std::array{12.345678f, nan, 0.0f, 1.0f / 3.0f}[c]))
        << "column " << c;
  }
  EXPECT_TRUE(loaded->scans[1].bottom_range_m.empty());
}

TEST(SurveyBottom, ABottomNotOfOneRangePerColumnSkipsItsScanNamingTheKey) {
  TempDir dir;
  write_survey(dir, "",
               {"bottom_range_m = [1, 2, 3, 4, 5, 6, 7, nan]\n",  // 8 columns: kept
                "bottom_range_m = [1.5, 2]\n",                    // 1
                "bottom_range_m = [1, 2, 3, 4, 5, 6, 7, -8]\n",   // 2
                "bottom_range_m = \"deep\"\n"});                  // 3
  auto loaded = load_survey(dir.path());
  ASSERT_TRUE(loaded.ok()) << loaded.error().message;
  ASSERT_EQ(loaded->scans.size(), 1u);
  EXPECT_EQ(loaded->scans[0].bottom_range_m.size(), 8u);
  const auto header = [&](int n) { return (dir / fmt::format("scans/{:06}.toml", n)).string(); };
  EXPECT_THAT(loaded->problems,
              ::testing::ElementsAre(
                  AllOf(HasSubstr(header(1)),
                        HasSubstr("bottom_range_m has 2 ranges for 8 columns (must be one per "
                                  "column)")),
                  AllOf(HasSubstr(header(2)), HasSubstr("bottom_range_m[7] is -8 m")),
                  HasSubstr(header(3) + ":3: bottom_range_m is a string (must be metres per "
                                        "column, nan for none)")));
}

TEST(SurveyMetadata, ABadTableInSurveyTomlMakesTheSurveyUnusableNamingTheLine) {
  TempDir dir;
  write_survey(dir, "\n[metadata]\nmodality = \"sonar\"\ndb_quantity = \"Ts\"\ndb_range = [1, 2]\n",
               {""});
  auto loaded = load_survey(dir.path());
  ASSERT_FALSE(loaded.ok());
  EXPECT_THAT(loaded.error().message,
              HasSubstr((dir / "survey.toml").string() +
                        ":8: metadata.db_quantity is \"Ts\" (must be \"Sv\", \"TS\" or "
                        "\"amplitude\"; case matters)"));
}

}  // namespace
}  // namespace echoslice::io
