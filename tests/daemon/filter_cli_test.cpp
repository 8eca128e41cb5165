// `echoslice filter` and `echoslice bench filter` as a user runs them.

#include <cmath>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "echoslice/io/survey_reader.hpp"
#include "run_command.hpp"
#include "temp_dir.hpp"

namespace {

using echoslice::testing::quoted;
using echoslice::testing::run_command;
using echoslice::testing::TempDir;
using ::testing::HasSubstr;

std::string echoslice_cli(const std::string& arguments) {
  return quoted(ECHOSLICE_CLI_PATH) + " " + arguments;
}

// Sum of squared differences between horizontally neighbouring pixels: speckle's share of
// the image, which a speckle filter must lower.
double roughness(const echoslice::io::Scan& scan) {
  double sum = 0.0;
  for (std::uint32_t v = 0; v < scan.height; ++v) {
    for (std::uint32_t u = 1; u < scan.width; ++u) {
      const double d = scan.intensity(u, v) - scan.intensity(u - 1, v);
      sum += d * d;
    }
  }
  return sum;
}

TEST(FilterCli, FiltersEveryScanAndKeepsWhatDescribesIt) {
  TempDir dir;
  const std::string raw = quoted((dir / "raw").string());
  const std::string out = quoted((dir / "filtered").string());
  const auto synth = run_command(
      echoslice_cli("synth " + raw + " --kind ultrasound --pings 3 --width 64 --height 48"));
  ASSERT_EQ(synth.exit_status, 0) << synth.output;
  const auto filtered =
      run_command(echoslice_cli("filter " + raw + " -o " + out + " --threads 2 --step-deg 10"));
  ASSERT_EQ(filtered.exit_status, 0) << filtered.output;
  EXPECT_THAT(filtered.output, HasSubstr("3 scans written"));

  auto before = echoslice::io::load_survey(dir / "raw");
  auto after = echoslice::io::load_survey(dir / "filtered");
  ASSERT_TRUE(before.ok()) << before.error().message;
  ASSERT_TRUE(after.ok()) << after.error().message;
  ASSERT_EQ(after->scans.size(), 3u);
  EXPECT_THAT(after->manifest.description, HasSubstr("angle step 10°, n = 5, m = 5"));
  for (std::size_t i = 0; i < 3; ++i) {
    const auto& a = before->scans[i];
    const auto& b = after->scans[i];
    EXPECT_EQ(b.width, a.width);
    EXPECT_EQ(b.height, a.height);
    EXPECT_EQ(b.pixel_format, a.pixel_format);
    EXPECT_EQ(b.geometry, a.geometry);
    EXPECT_EQ(b.valid_extent, a.valid_extent);
    EXPECT_EQ(b.timestamp_s, a.timestamp_s);
    EXPECT_NE(b.pixels, a.pixels);
    // The phantom's speckle: neighbour differences drop at least by half after filtering.
    EXPECT_LT(roughness(b), 0.5 * roughness(a)) << "scan " << i;
  }
}

TEST(FilterCli, UnusableParametersAreRefusedWithTheAcceptedRange) {
  TempDir dir;
  const auto run = run_command(echoslice_cli("filter " + quoted((dir / "none").string()) + " -o " +
                                             quoted((dir / "o").string()) + " --samples 0"));
  EXPECT_NE(run.exit_status, 0);
  EXPECT_THAT(run.output, HasSubstr("--samples"));
}

}  // namespace
