// `echoslice send` into real TCP and UDP scan sources on loopback: the recording's scans
// arrive in order and bit-exact; a refused connection, refused datagrams and a bad --to are
// clear errors.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "echoslice/io/sources/tcp_scan_server.hpp"
#include "echoslice/io/sources/udp_scan_receiver.hpp"
#include "echoslice/io/survey/survey_reader.hpp"
#include "fixtures/temp_dir.hpp"
#include "process/run_command.hpp"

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

TEST(SendCli, StreamsASurveyIntoAUdpSourceInOrderAndBitExact) {
  testing::TempDir dir;
  const std::string survey = testing::quoted((dir / "s").string());
  ASSERT_EQ(run_command(cli("synth " + survey + " --pings 12 --width 40 --height 30")).exit_status,
            0);
  io::ScanQueue queue(16);  // UDP cannot wait for the consumer: room for the whole survey
  io::UdpScanReceiver receiver("127.0.0.1", 0, queue);
  // 1000-byte datagrams: each 40 × 30 scan's frame travels in two fragments.
  const auto sent = run_command(cli("send " + survey +
                                    " --to udp://127.0.0.1:" + std::to_string(receiver.port()) +
                                    " --speed 0 --datagram-bytes 1000"));
  std::vector<io::Scan> received;
  for (int i = 0; i < 200 && received.size() < 12; ++i) {
    for (io::Scan& s : queue.take_all(std::chrono::milliseconds(50))) received.push_back(s);
  }
  ASSERT_EQ(sent.exit_status, 0) << sent.output;
  EXPECT_THAT(sent.output, HasSubstr("sent 12 scans"));
  EXPECT_THAT(sent.output,
              HasSubstr("in 24 datagrams) to udp://127.0.0.1:" + std::to_string(receiver.port())));
  auto survey_scans = io::load_survey(dir / "s");
  ASSERT_TRUE(survey_scans.ok());
  ASSERT_EQ(received.size(), 12u);
  for (std::size_t i = 0; i < 12; ++i) {
    EXPECT_EQ(received[i].sequence, survey_scans->scans[i].sequence);
    EXPECT_EQ(received[i].timestamp_s, survey_scans->scans[i].timestamp_s);
    EXPECT_EQ(received[i].pixels, survey_scans->scans[i].pixels);
  }
  EXPECT_EQ(receiver.counters().accepted.load(), 12u);
  EXPECT_EQ(receiver.counters().rejected_total(), 0u);
}

TEST(SendCli, TcpCanBeNamedAndABadDestinationIsAClearError) {
  testing::TempDir dir;
  const std::string survey = testing::quoted((dir / "s").string());
  ASSERT_EQ(run_command(cli("synth " + survey + " --pings 2 --width 8 --height 8")).exit_status, 0);
  io::ScanQueue queue(4);
  io::TcpScanServer server("127.0.0.1", 0, queue);
  const std::string port = std::to_string(server.port());
  const auto tcp =
      run_command(cli("send " + survey + " --to tcp://127.0.0.1:" + port + " --speed 0"));
  EXPECT_EQ(tcp.exit_status, 0) << tcp.output;
  EXPECT_THAT(tcp.output, HasSubstr("sent 2 scans"));
  const auto scheme = run_command(cli("send " + survey + " --to ftp://127.0.0.1:" + port));
  EXPECT_EQ(scheme.exit_status, 2);
  EXPECT_THAT(scheme.output, HasSubstr("--to ftp://127.0.0.1:" + port +
                                       ": expected HOST:PORT, tcp://HOST:PORT or udp://HOST:PORT"));
  const auto datagrams =
      run_command(cli("send " + survey + " --to 127.0.0.1:" + port + " --datagram-bytes 1400"));
  EXPECT_EQ(datagrams.exit_status, 2);
  EXPECT_THAT(datagrams.output, HasSubstr("--datagram-bytes applies to udp:// only"));
}

TEST(SendCli, DatagramsNobodyReceivesAreAClearError) {
  testing::TempDir dir;
  const std::string survey = testing::quoted((dir / "s").string());
  ASSERT_EQ(run_command(cli("synth " + survey + " --pings 3 --width 8 --height 8")).exit_status, 0);
  std::uint16_t closed_port = 0;
  {
    io::ScanQueue queue(1);
    io::UdpScanReceiver receiver("127.0.0.1", 0, queue);
    closed_port = receiver.port();
  }  // nobody receives there now
  // At the recorded pace (~0.8 s a ping), the kernel has the first datagram's ICMP report
  // before the second scan leaves.
  const auto sent =
      run_command(cli("send " + survey + " --to udp://127.0.0.1:" + std::to_string(closed_port)));
  EXPECT_EQ(sent.exit_status, 2);
  EXPECT_THAT(sent.output,
              HasSubstr("udp://127.0.0.1:" + std::to_string(closed_port) + ": datagrams refused"));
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
