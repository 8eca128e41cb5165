// `echoslice filter` and `echoslice bench filter` as a user runs them.

#include <cmath>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "echoslice/io/survey/survey_reader.hpp"
#include "echoslice/io/survey/survey_writer.hpp"
#include "fixtures/temp_dir.hpp"
#include "process/run_command.hpp"
#include "reference/scan_factory.hpp"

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

namespace {

// A stack of parallel scans 0.5 mm apart, speckled: what a sweep exported as a volume is.
void write_stack(const std::filesystem::path& dir, double uneven_step_m = 0.0) {
  echoslice::io::SurveyManifest manifest;
  manifest.name = "stack";
  auto writer = echoslice::io::SurveyWriter::create(dir, manifest);
  ASSERT_TRUE(writer.ok()) << writer.error().message;
  std::uint32_t state = 99;
  for (std::uint32_t k = 0; k < 12; ++k) {
    echoslice::io::Scan scan = echoslice::testing::make_scan(32, 24);
    scan.sequence = k;
    scan.timestamp_s = 1.0 + 0.05 * k;
    const double z = 0.5e-3 * k + (k == 7 ? uneven_step_m : 0.0);
    scan.pose[3] = glm::dvec4(0.0, 0.0, z, 1.0);
    for (std::uint8_t& p : scan.pixels) {
      state = state * 1664525u + 1013904223u;
      p = static_cast<std::uint8_t>(96 + (state >> 26));  // 96..159: speckle about a level
    }
    ASSERT_TRUE(writer->write(scan).ok());
  }
}

}  // namespace

TEST(FilterCli, VolumeModeFiltersAStackOfParallelScansAsOneVolume) {
  TempDir dir;
  write_stack(dir / "stack");
  const auto filtered =
      run_command(echoslice_cli("filter " + quoted((dir / "stack").string()) + " -o " +
                                quoted((dir / "out").string()) + " --volume --threads 2"));
  ASSERT_EQ(filtered.exit_status, 0) << filtered.output;
  EXPECT_THAT(filtered.output, HasSubstr("as a 32×24×12 volume"));
  auto before = echoslice::io::load_survey(dir / "stack");
  auto after = echoslice::io::load_survey(dir / "out");
  ASSERT_TRUE(before.ok() && after.ok());
  ASSERT_EQ(after->scans.size(), 12u);
  double rough_before = 0.0, rough_after = 0.0;
  for (std::size_t k = 0; k < 12; ++k) {
    EXPECT_EQ(after->scans[k].pose, before->scans[k].pose);
    rough_before += roughness(before->scans[k]);
    rough_after += roughness(after->scans[k]);
  }
  EXPECT_LT(rough_after, 0.25 * rough_before);  // speckle smoothed along the volume's streamlines
}

TEST(FilterCli, VolumeModeRefusesAStackThatIsNotEquallySpaced) {
  TempDir dir;
  write_stack(dir / "stack", 0.2e-3);
  const auto filtered =
      run_command(echoslice_cli("filter " + quoted((dir / "stack").string()) + " -o " +
                                quoted((dir / "out").string()) + " --volume"));
  EXPECT_EQ(filtered.exit_status, 1);
  EXPECT_THAT(filtered.output, HasSubstr("--volume: scan 7"));
}
