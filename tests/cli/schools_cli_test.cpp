// `echoslice schools`: the JSON the issue names, each synthetic school near its analytic centre
// (ground_truth.toml, read here), Kongsberg files without schools, and errors that say what.

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "fixtures/shared_data.hpp"
#include "fixtures/temp_dir.hpp"
#include "process/run_command.hpp"

namespace {

using echoslice::testing::quoted;
using echoslice::testing::run_command;
using echoslice::testing::shared_data_dir;
using echoslice::testing::TempDir;
using nlohmann::json;
using ::testing::HasSubstr;

// The school centres of a synthetic survey's ground_truth.toml ([[school]] centre_m lines), as
// written at the survey's start (they drift under 0.3 m/s).
std::vector<std::array<double, 3>> truth_centres(const std::filesystem::path& survey) {
  std::ifstream in(survey / "ground_truth.toml");
  std::vector<std::array<double, 3>> out;
  std::string line;
  bool in_school = false;
  while (std::getline(in, line)) {
    if (line.rfind("[[school]]", 0) == 0) in_school = true;
    if (in_school && line.rfind("centre_m = [", 0) == 0) {
      std::array<double, 3> c{};
      std::sscanf(line.c_str(), "centre_m = [%lf, %lf, %lf]", &c[0], &c[1], &c[2]);
      out.push_back(c);
      in_school = false;
    }
  }
  return out;
}

TEST(SchoolsCli, WritesEachSchoolWithTheFieldsNamedAndNearItsAnalyticCentre) {
  TempDir dir;
  const auto survey = dir.path() / "survey";
  ASSERT_EQ(run_command(fmt::format("{} synth {} --pings 64 --seed 1", quoted(ECHOSLICE_CLI_PATH),
                                    quoted(survey.string())))
                .exit_status,
            0);
  const auto out = dir.path() / "schools.json";
  const auto run = run_command(fmt::format("{} schools {} --json {}", quoted(ECHOSLICE_CLI_PATH),
                                           quoted(survey.string()), quoted(out.string())));
  ASSERT_EQ(run.exit_status, 0) << run.output;
  EXPECT_THAT(run.output, HasSubstr("1 schools in 64 pings (threshold 0.444 = -50.0 dB"));
  std::ifstream file(out);
  const json report = json::parse(file);
  ASSERT_EQ(report["schools"].size(), 1u) << report.dump(2);
  const json& s = report["schools"][0];
  for (const char* key : {"id", "centroid_m", "volume_m3", "bounds_m", "mean_intensity",
                          "mean_sv_db", "first_ping", "last_ping", "depth_m", "biomass_index"}) {
    EXPECT_TRUE(s.contains(key)) << key;
  }
  EXPECT_EQ(s["centroid_m"].size(), 3u);
  EXPECT_EQ(s["bounds_m"].size(), 2u);
  // The seed's one school: the vessel passes it mid-track; its centre within a few metres
  // (the swath sees all of it; the drift is under 0.3 m/s).
  const auto centres = truth_centres(survey);
  ASSERT_EQ(centres.size(), 1u);
  const double dx = s["centroid_m"][0].get<double>() - centres[0][0];
  const double dy = s["centroid_m"][1].get<double>() - centres[0][1];
  const double dz = s["centroid_m"][2].get<double>() - centres[0][2];
  EXPECT_LT(std::sqrt(dx * dx + dy * dy + dz * dz), 8.0);
  EXPECT_GT(s["volume_m3"].get<double>(), 1000.0);
  EXPECT_GT(s["mean_sv_db"].get<double>(), -50.0) << "at or above the threshold on average";
  EXPECT_LT(s["mean_sv_db"].get<double>(), -30.0) << "the schools' peak Sv is -36 to -30 dB";
  EXPECT_LT(s["first_ping"].get<int>(), s["last_ping"].get<int>());
  EXPECT_NEAR(s["depth_m"].get<double>(), -s["centroid_m"][2].get<double>(), 1e-9);
}

TEST(SchoolsCli, KongsbergFilesHoldNoSchoolAndBadFlagsSayWhy) {
  ECHOSLICE_REQUIRE_SHARED_DATA("sonar/kmall/em2042-ostend.kmall");
  const auto kmall = (shared_data_dir() / "sonar/kmall/em2042-ostend.kmall").string();
  const auto run =
      run_command(fmt::format("{} schools {}", quoted(ECHOSLICE_CLI_PATH), quoted(kmall)));
  EXPECT_EQ(run.exit_status, 0) << run.output;
  EXPECT_THAT(run.output, HasSubstr("0 schools in 5 pings"));
  EXPECT_THAT(run.output, HasSubstr("seabed left out on 5 pings"));
  const auto bad = run_command(
      fmt::format("{} schools {} --threshold 1.5", quoted(ECHOSLICE_CLI_PATH), quoted(kmall)));
  EXPECT_EQ(bad.exit_status, 2);
  EXPECT_THAT(bad.output, HasSubstr("--threshold 1.5: must be auto or an intensity in [0, 1]"));
  const auto missing =
      run_command(fmt::format("{} schools /nonexistent/survey", quoted(ECHOSLICE_CLI_PATH)));
  EXPECT_EQ(missing.exit_status, 2) << missing.output;
  EXPECT_THAT(missing.output, HasSubstr("echoslice schools: "));
}

}  // namespace
