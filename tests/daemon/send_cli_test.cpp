// `echoslice send` into a real TCP scan source on loopback: the recording's scans arrive in
// order and bit-exact; a refused connection is a clear error.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "echoslice/io/survey_reader.hpp"
#include "echoslice/io/tcp_scan_server.hpp"
#include "run_command.hpp"
#include "temp_dir.hpp"

namespace echoslice {
namespace {

using echoslice::testing::run_command;
using ::testing::HasSubstr;

std::string cli(const std::string& arguments) {
  return testing::quoted(ECHOSLICE_CLI_PATH) + " " + arguments;
}

TEST(SendCli, StreamsASurveyIntoATcpSourceInOrderAndBitExact) {
  testing::TempDir dir;
  const std::string survey = testing::quoted((dir / "s").string());
  ASSERT_EQ(run_command(cli("synth " + survey + " --pings 12 --width 40 --height 30")).exit_status,
            0);
  io::ScanQueue queue(4);  // smaller than the survey: the sender waits, nothing is lost
  io::TcpScanServer server("127.0.0.1", 0, queue);
  const auto sent = run_command(
      cli("send " + survey + " --to 127.0.0.1:" + std::to_string(server.port()) + " --speed 0"));
  // send returns once every frame is written; the queue may still hold the last few.
  std::vector<io::Scan> received;
  for (int i = 0; i < 200 && received.size() < 12; ++i) {
    for (io::Scan& s : queue.take_all(std::chrono::milliseconds(50))) received.push_back(s);
  }
  ASSERT_EQ(sent.exit_status, 0) << sent.output;
  EXPECT_THAT(sent.output, HasSubstr("sent 12 scans"));
  auto survey_scans = io::load_survey(dir / "s");
  ASSERT_TRUE(survey_scans.ok());
  ASSERT_EQ(received.size(), 12u);
  for (std::size_t i = 0; i < 12; ++i) {
    EXPECT_EQ(received[i].sequence, survey_scans->scans[i].sequence);
    EXPECT_EQ(received[i].timestamp_s, survey_scans->scans[i].timestamp_s);
    EXPECT_EQ(received[i].pixels, survey_scans->scans[i].pixels);
  }
  EXPECT_EQ(server.counters().accepted.load(), 12u);
}

TEST(SendCli, ARefusedConnectionIsAClearError) {
  testing::TempDir dir;
  const std::string survey = testing::quoted((dir / "s").string());
  ASSERT_EQ(run_command(cli("synth " + survey + " --pings 2 --width 8 --height 8")).exit_status, 0);
  std::uint16_t closed_port = 0;
  {
    io::ScanQueue queue(1);
    io::TcpScanServer server("127.0.0.1", 0, queue);
    closed_port = server.port();
  }  // nobody listens there now
  const auto sent = run_command(
      cli("send " + survey + " --to 127.0.0.1:" + std::to_string(closed_port) + " 2>&1"));
  EXPECT_EQ(sent.exit_status, 2);
  EXPECT_THAT(sent.output, HasSubstr("cannot connect to 127.0.0.1:" + std::to_string(closed_port)));
  const auto bad = run_command(cli("send " + survey + " --to localhost 2>&1"));
  EXPECT_EQ(bad.exit_status, 2);
  EXPECT_THAT(bad.output, HasSubstr("--to localhost: expected HOST:PORT"));
}

}  // namespace
}  // namespace echoslice
