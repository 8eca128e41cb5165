// echosliced as a user runs it: the real executable in the background, configured by flags,
// fed over real sockets on loopback by `echoslice send` and by hand-made frames, stopped by
// SIGTERM. What it did is read back from its status file and its frame file.

#include <algorithm>
#include <chrono>
#include <cstring>
#include <fstream>
#include <limits>
#include <regex>
#include <sstream>
#include <thread>
#include <utility>

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>
#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <boost/asio.hpp>
#include <nlohmann/json.hpp>

#include "clients/frame_stream_client.hpp"
#include "clients/igtl_test_server.hpp"
#include "echoslice/io/wire/wire_protocol.hpp"
#include "fixtures/temp_dir.hpp"
#include "process/child_process.hpp"
#include "process/echosliced_status.hpp"
#include "process/run_command.hpp"
#include "reference/scan_factory.hpp"

namespace echoslice {
namespace {

using nlohmann::json;
using testing::ChildProcess;
using testing::daemon_args;
using ::testing::HasSubstr;
using testing::listening_port;
using testing::read_status;
using testing::run_command;
using testing::status_when;
using namespace std::chrono_literals;

// Pixels of the frame file that are not the black background.
std::size_t lit_pixels(const std::filesystem::path& file, int width, int height) {
  OIIO::ImageBuf image(file.string());
  EXPECT_TRUE(image.read()) << file << ": " << image.geterror();
  EXPECT_EQ(image.spec().width, width);
  EXPECT_EQ(image.spec().height, height);
  const int channels = image.spec().nchannels;
  std::vector<float> pixels(static_cast<std::size_t>(width * height * channels));
  EXPECT_TRUE(image.get_pixels(image.roi(), OIIO::TypeDesc::FLOAT, pixels.data()));
  std::size_t lit = 0;
  for (std::size_t i = 0; i + 2 < pixels.size(); i += static_cast<std::size_t>(channels)) {
    if (pixels[i] + pixels[i + 1] + pixels[i + 2] > 0.02f) ++lit;
  }
  return lit;
}

TEST(Echosliced, RunsOnItsSyntheticDefaultAndWritesFramesAndStatus) {
  testing::TempDir dir;
  ChildProcess daemon(daemon_args(dir, {"--run-for", "4"}), dir / "log.txt");
  const auto exit_status = daemon.wait(60s);
  ASSERT_EQ(exit_status, 0) << daemon.output();
  const auto status = read_status(dir);
  ASSERT_TRUE(status);
  EXPECT_THAT(std::string((*status)["sources"][0]["source"]), HasSubstr("synthetic sonar"));
  EXPECT_GE((*status)["sources"][0]["accepted"].get<int>(), 10) << status->dump(2);
  EXPECT_EQ((*status)["store"]["stored"], (*status)["sources"][0]["accepted"]);
  EXPECT_GE((*status)["frames"]["rendered"].get<int>(), 1);
  EXPECT_GT(lit_pixels(dir / "frame.png", 96, 64), 50u);
  EXPECT_THAT(daemon.output(), HasSubstr("source: synthetic sonar"));
}

TEST(Echosliced, RendersAStreamFromEchosliceSendCountsEveryScanAndStopsOnSigterm) {
  testing::TempDir dir;
  const std::string survey = (dir / "survey").string();
  ASSERT_EQ(run_command(testing::quoted(ECHOSLICE_CLI_PATH) + " synth " + testing::quoted(survey) +
                        " --pings 40 --width 24 --height 48")
                .exit_status,
            0);
  // A fixed camera: follow mode's camera still settling after the last ping renders frames
  // that show no new scan, which the count below would take for scans (seen under the
  // sanitizers, whose slower render thread ends the stream with the camera still moving).
  ChildProcess daemon(
      daemon_args(dir, {"--source", R"({type = "tcp", listen = "127.0.0.1:0"})", "--set",
                        "ingest.queue_capacity=4", "--set", "camera.follow=false"}),
      dir / "log.txt");
  const auto listening = status_when(dir, daemon, [](const json&) { return true; });
  ASSERT_TRUE(listening) << daemon.output();
  const std::uint16_t port = listening_port(*listening);
  const auto sent =
      run_command(testing::quoted(ECHOSLICE_CLI_PATH) + " send " + testing::quoted(survey) +
                  " --to 127.0.0.1:" + std::to_string(port) + " --speed 0");
  ASSERT_EQ(sent.exit_status, 0) << sent.output;
  const auto all_in = status_when(dir, daemon, [](const json& s) {
    return s["store"]["stored"] == 40 && s["frames"]["rendered"].get<int>() >= 1;
  });
  ASSERT_TRUE(all_in) << daemon.output();
  daemon.signal(SIGTERM);
  ASSERT_EQ(daemon.wait(30s), 0) << daemon.output();
  const auto last = read_status(dir);
  ASSERT_TRUE(last);
  EXPECT_EQ((*last)["sources"][0]["accepted"], 40);
  EXPECT_EQ((*last)["sources"][0]["rejected"], 0);
  EXPECT_EQ((*last)["store"]["refused"], 0);
  // Every scan reached the store, each in a frame of its own or in a later one.
  EXPECT_EQ((*last)["frames"]["rendered"].get<int>() +
                (*last)["frames"]["scans_without_own_frame"].get<int>(),
            40);
  EXPECT_GT(lit_pixels(dir / "frame.png", 96, 64), 50u);
  EXPECT_THAT(daemon.output(), HasSubstr("stopped by SIGTERM"));
  // No partial file left behind.
  for (const auto& entry : std::filesystem::directory_iterator(dir.path())) {
    EXPECT_THAT(entry.path().filename().string(), ::testing::Not(HasSubstr(".partial")));
  }
}

// Live and batch agree: a synthetic survey sent into echosliced gives the schools that
// `echoslice schools` finds in it — the same ids, pings and volumes (one detector, the same
// store rule) — in /status, with the log naming each closed school.
TEST(Echosliced, FindsTheSchoolsOfAStreamAsEchosliceSchoolsFindsThemInTheFile) {
  testing::TempDir dir;
  const std::string survey = (dir / "survey").string();
  ASSERT_EQ(run_command(testing::quoted(ECHOSLICE_CLI_PATH) + " synth " + testing::quoted(survey) +
                        " --pings 64 --seed 2")
                .exit_status,
            0);
  const auto batch =
      run_command(testing::quoted(ECHOSLICE_CLI_PATH) + " schools " + testing::quoted(survey) +
                  " --json " + testing::quoted((dir / "schools.json").string()));
  ASSERT_EQ(batch.exit_status, 0) << batch.output;
  std::ifstream file(dir / "schools.json");
  const json expected = json::parse(file);
  ASSERT_GE(expected["schools"].size(), 1u) << batch.output;
  ChildProcess daemon(daemon_args(dir, {"--source", R"({type = "tcp", listen = "127.0.0.1:0"})"}),
                      dir / "log.txt");
  const auto listening = status_when(dir, daemon, [](const json&) { return true; });
  ASSERT_TRUE(listening) << daemon.output();
  const auto sent =
      run_command(testing::quoted(ECHOSLICE_CLI_PATH) + " send " + testing::quoted(survey) +
                  " --to 127.0.0.1:" + std::to_string(listening_port(*listening)) + " --speed 0");
  ASSERT_EQ(sent.exit_status, 0) << sent.output;
  const std::size_t closed = expected["schools"].size();
  const auto all_in = status_when(dir, daemon, [&](const json& s) {
    return s["store"]["stored"] == 64 && s["schools"]["closed"].get<std::size_t>() >= closed;
  });
  ASSERT_TRUE(all_in) << daemon.output();
  const json& schools = (*all_in)["schools"];
  EXPECT_NEAR(schools["threshold"].get<double>(), 40.0 / 90.0, 1e-9) << "−50 dB Sv";
  std::size_t matched = 0;
  for (const json& want : expected["schools"]) {
    for (const json& got : schools["list"]) {
      if (got["id"] != want["id"]) continue;
      ++matched;
      EXPECT_FALSE(got["open"].get<bool>());
      EXPECT_EQ(got["first_ping"], want["first_ping"]);
      EXPECT_EQ(got["last_ping"], want["last_ping"]);
      EXPECT_NEAR(got["volume_m3"].get<double>(), want["volume_m3"].get<double>(), 1e-6);
      EXPECT_NEAR(got["mean_sv_db"].get<double>(), want["mean_sv_db"].get<double>(), 1e-9);
      EXPECT_THAT(daemon.output(),
                  HasSubstr(fmt::format("school {}: {:.0f} m³", want["id"].get<int>(),
                                        want["volume_m3"].get<double>())));
    }
  }
  EXPECT_EQ(matched, closed) << schools.dump(2);
  daemon.signal(SIGTERM);
  ASSERT_EQ(daemon.wait(30s), 0) << daemon.output();
}

io::Scan scan_number(std::uint64_t n) {
  io::Scan scan = testing::make_scan(16, 12);
  scan.sequence = n;
  scan.timestamp_s = 50.0 + static_cast<double>(n);
  scan.pose[3] = glm::dvec4(0.0, 0.01 * static_cast<double>(n), 0.0, 1.0);
  return scan;
}

TEST(Echosliced, SurvivesTheMalformedBatteryAndKeepsEveryValidScanAroundIt) {
  testing::TempDir dir;
  ChildProcess daemon(daemon_args(dir, {"--source", R"({type = "tcp", listen = "127.0.0.1:0"})",
                                        "--set", "ingest.max_frame_bytes=1048576"}),
                      dir / "log.txt");
  const auto listening = status_when(dir, daemon, [](const json&) { return true; });
  ASSERT_TRUE(listening) << daemon.output();
  const std::uint16_t port = listening_port(*listening);

  std::uint64_t next = 1;
  std::vector<std::uint8_t> stream;
  auto append = [&](const std::vector<std::uint8_t>& bytes) {
    stream.insert(stream.end(), bytes.begin(), bytes.end());
  };
  auto valid = [&] { append(io::encode_scan(scan_number(next++))); };
  valid();
  append({'n', 'o', 't', ' ', 'a', ' ', 'f', 'r', 'a', 'm', 'e'});  // garbage
  valid();
  auto checksum = io::encode_scan(scan_number(100));
  checksum[io::kFrameHeaderBytes + 40] ^= 0x10;
  append(checksum);
  valid();
  auto version = io::encode_scan(scan_number(101));
  version[4] = 7;
  append(version);
  valid();
  io::Scan nan_pose = scan_number(102);
  nan_pose.pose[3][0] = std::numeric_limits<double>::quiet_NaN();
  append(io::encode_scan(nan_pose));
  valid();
  io::Scan mismatch = scan_number(103);
  mismatch.pixels.resize(mismatch.pixels.size() - 3);
  append(io::encode_scan(mismatch));
  valid();
  io::Scan zero = scan_number(104);
  zero.width = 0;
  zero.pixels.clear();
  append(io::encode_scan(zero));
  valid();
  auto oversized = io::encode_scan(scan_number(105));
  const std::uint32_t huge = 0x7fffffff;
  std::memcpy(oversized.data() + 8, &huge, 4);
  append(oversized);  // its magic is skipped, the rest of it is one run of garbage
  valid();
  const auto cut = io::encode_scan(scan_number(next));
  append(std::vector<std::uint8_t>(cut.begin(), cut.begin() + 100));  // the sender dies here

  {
    boost::asio::io_context context;
    boost::asio::ip::tcp::socket socket(context);
    socket.connect({boost::asio::ip::make_address("127.0.0.1"), port});
    boost::asio::write(socket, boost::asio::buffer(stream));
  }  // closed mid-frame
  {  // and a sender that comes back
    boost::asio::io_context context;
    boost::asio::ip::tcp::socket socket(context);
    socket.connect({boost::asio::ip::make_address("127.0.0.1"), port});
    boost::asio::write(socket, boost::asio::buffer(io::encode_scan(scan_number(next++))));
  }
  const std::uint64_t valid_scans = next - 1;  // 8 in the battery, 1 after it
  const auto done = status_when(dir, daemon, [&](const json& s) {
    return s["store"]["stored"] == valid_scans && s["sources"][0]["rejected"] == 9;
  });
  ASSERT_TRUE(done) << daemon.output() << (read_status(dir) ? read_status(dir)->dump(2) : "");
  const json reasons = (*done)["sources"][0]["rejected_by_reason"];
  EXPECT_EQ(reasons["garbage"], 2);
  EXPECT_EQ(reasons["bad_checksum"], 1);
  EXPECT_EQ(reasons["bad_version"], 1);
  EXPECT_EQ(reasons["invalid_scan"], 2);
  EXPECT_EQ(reasons["malformed"], 1);
  EXPECT_EQ(reasons["oversized"], 1);
  EXPECT_EQ(reasons["truncated"], 1);
  EXPECT_EQ((*done)["sources"][0]["connections"], 2);
  // Each rejection is in the log with its reason and where in the stream it was.
  EXPECT_THAT(daemon.output(), HasSubstr("rejected (bad_checksum)"));
  EXPECT_THAT(daemon.output(), HasSubstr("rejected (truncated)"));
  daemon.signal(SIGINT);
  EXPECT_EQ(daemon.wait(30s), 0) << daemon.output();
}

TEST(Echosliced, ReplaysARecordingAndIngestsAWatchedDirectoryAsTheAcquisitionWritesIt) {
  testing::TempDir dir;
  const auto recorded = dir / "recorded";
  ASSERT_EQ(run_command(testing::quoted(ECHOSLICE_CLI_PATH) + " synth " +
                        testing::quoted(recorded.string()) + " --pings 30 --width 24 --height 48")
                .exit_status,
            0);
  // The acquisition's directory: its survey.toml now, its scans one by one later.
  const auto live = dir / "live";
  std::filesystem::create_directories(live / "scans");
  std::filesystem::copy_file(recorded / "survey.toml", live / "survey.toml");
  ChildProcess daemon(
      daemon_args(
          dir, {"--source", "{type = \"replay\", speed = 0, path = \"" + recorded.string() + "\"}",
                "--source", "{type = \"watch\", directory = \"" + live.string() + "\"}"}),
      dir / "log.txt");
  const auto replayed = status_when(dir, daemon, [](const json& s) {
    return s["sources"][0]["accepted"] == 30 && s["sources"][0]["running"] == false;
  });
  ASSERT_TRUE(replayed) << daemon.output();
  EXPECT_EQ((*replayed)["sources"][1]["accepted"], 0);
  // Later scans than the replay's (the store takes scans in time order): the watched
  // directory gets the recording's scans with their times moved on by an hour.
  std::vector<std::filesystem::path> headers;
  for (const auto& entry : std::filesystem::directory_iterator(recorded / "scans")) {
    if (entry.path().extension() == ".toml") headers.push_back(entry.path());
  }
  std::sort(headers.begin(), headers.end());
  for (std::size_t i = 0; i < 5; ++i) {
    const auto bitmap = std::filesystem::path(headers[i]).replace_extension(".png");
    std::filesystem::copy_file(bitmap, live / "scans" / bitmap.filename());
    std::ifstream in(headers[i]);
    std::stringstream text;
    text << in.rdbuf();
    const std::string shifted =
        std::regex_replace(text.str(), std::regex(R"(timestamp = (\d+)\.)"), "timestamp = 9$1.");
    std::ofstream(live / "scans" / headers[i].filename()) << shifted;
  }
  const auto watched = status_when(dir, daemon, [](const json& s) {
    return s["sources"][1]["accepted"] == 5 && s["store"]["stored"] == 35;
  });
  ASSERT_TRUE(watched) << daemon.output() << (read_status(dir) ? read_status(dir)->dump(2) : "");
  EXPECT_EQ((*watched)["store"]["refused"], 0);
  daemon.signal(SIGTERM);
  EXPECT_EQ(daemon.wait(30s), 0) << daemon.output();
}

TEST(Echosliced, FiltersASourcesScansOnTheirWayToTheStore) {
  testing::TempDir dir;
  ChildProcess daemon(
      daemon_args(dir, {"--source",
                        R"({type = "synthetic", kind = "ultrasound", rate_hz = 40, count = 20, )"
                        R"(filter = {angle_step_deg = 20, threads = 2}})"}),
      dir / "log.txt");
  const auto done = status_when(dir, daemon, [](const json& s) {
    return s["store"]["stored"] == 20 && s["sources"][0].contains("filter") &&
           s["sources"][0]["filter"]["filtered"] == 20;
  });
  ASSERT_TRUE(done) << daemon.output() << (read_status(dir) ? read_status(dir)->dump(2) : "");
  EXPECT_GT((*done)["sources"][0]["filter"]["mean_ms"].get<double>(), 0.0);
  EXPECT_THAT(daemon.output(), HasSubstr("speckle-filtered (streamline, 20° steps)"));
  daemon.signal(SIGTERM);
  EXPECT_EQ(daemon.wait(30s), 0) << daemon.output();
}

TEST(Echosliced, TakesAStreamOverUdpAndWaitsForAnAbsentUsbDevice) {
  testing::TempDir dir;
  const std::string survey = (dir / "survey").string();
  ASSERT_EQ(run_command(testing::quoted(ECHOSLICE_CLI_PATH) + " synth " + testing::quoted(survey) +
                        " --pings 25 --width 24 --height 48")
                .exit_status,
            0);
  // A VID:PID no device has: the source waits for it without failing the daemon.
  ChildProcess daemon(daemon_args(dir, {"--source", R"({type = "udp", listen = "127.0.0.1:0"})",
                                        "--source", R"({type = "usb", device = "1234:abcd"})"}),
                      dir / "log.txt");
  const auto listening = status_when(dir, daemon, [](const json&) { return true; });
  ASSERT_TRUE(listening) << daemon.output();
  const std::uint16_t port = listening_port(*listening);
  EXPECT_THAT(std::string((*listening)["sources"][1]["source"]),
              HasSubstr("waiting for device 1234:abcd"));
  // Recorded pace × 20: about 20 scans a second, well within a socket buffer.
  const auto sent =
      run_command(testing::quoted(ECHOSLICE_CLI_PATH) + " send " + testing::quoted(survey) +
                  " --to udp://127.0.0.1:" + std::to_string(port) + " --speed 20");
  ASSERT_EQ(sent.exit_status, 0) << sent.output;
  const auto all_in =
      status_when(dir, daemon, [](const json& s) { return s["store"]["stored"] == 25; });
  ASSERT_TRUE(all_in) << daemon.output() << (read_status(dir) ? read_status(dir)->dump(2) : "");
  EXPECT_EQ((*all_in)["sources"][0]["accepted"], 25);
  EXPECT_EQ((*all_in)["sources"][0]["rejected"], 0);
  EXPECT_EQ((*all_in)["sources"][1]["accepted"], 0);
  daemon.signal(SIGTERM);
  EXPECT_EQ(daemon.wait(30s), 0) << daemon.output();
}

TEST(Echosliced, TakesPlusServerFramesOverOpenIgtLinkIntoTheStore) {
  using namespace testing::igtl_server;
  ECHOSLICE_REQUIRE_SHARED_DATA(kSpine);
  ECHOSLICE_REQUIRE_SHARED_DATA(kSpineXml);
  ASSERT_GE(spine_frames().size(), kFrames);
  testing::TempDir dir;
  TestServer server;  // a PlusServer stand-in on loopback
  ASSERT_TRUE(server.ok());
  const std::string source =
      "{type = \"igtl\", connect = \"127.0.0.1:" + std::to_string(server.port()) + "\"}";
  ChildProcess daemon(daemon_args(dir, {"--source", source}), dir / "log.txt");
  igtl::ClientSocket::Pointer client = server.accept();
  ASSERT_TRUE(client) << daemon.output();
  for (const Frame& frame : spine_frames()) send(*client, *image_message(frame));
  const auto all_in = status_when(dir, daemon, [](const json& s) {
    return s["store"]["stored"] == kFrames && s["frames"]["rendered"].get<int>() >= 1;
  });
  ASSERT_TRUE(all_in) << daemon.output() << (read_status(dir) ? read_status(dir)->dump(2) : "");
  EXPECT_EQ((*all_in)["sources"][0]["accepted"], kFrames);
  EXPECT_EQ((*all_in)["sources"][0]["rejected"], 0);
  EXPECT_EQ((*all_in)["store"]["refused"], 0);
  daemon.signal(SIGTERM);
  EXPECT_EQ(daemon.wait(30s), 0) << daemon.output();
}

TEST(Echosliced, ConfigurationErrorsNameTheKeyAndLineAndExitWithStatusTwo) {
  testing::TempDir dir;
  const auto file = dir / "bad.toml";
  std::ofstream(file) << "[output]\nframe_file = \"x.png\"\nframe_fiel_interval_s = 2\n";
  auto result =
      run_command(testing::quoted(ECHOSLICED_PATH) + " --config " + testing::quoted(file.string()));
  EXPECT_EQ(result.exit_status, 2);
  EXPECT_THAT(result.output, HasSubstr("bad.toml:3: output.frame_fiel_interval_s: unknown key"));
  EXPECT_THAT(result.output, HasSubstr("output.frame_file_interval_s"));  // the known keys

  result = run_command(testing::quoted(ECHOSLICED_PATH) + R"( --source '{type = "tcpp"}')");
  EXPECT_EQ(result.exit_status, 2);
  EXPECT_THAT(result.output, HasSubstr("unknown source type \"tcpp\""));

  // A port in use is a start-up error naming the address.
  boost::asio::io_context context;
  boost::asio::ip::tcp::acceptor taken(context, {boost::asio::ip::make_address("127.0.0.1"), 0});
  const std::string port = std::to_string(taken.local_endpoint().port());
  result = run_command(testing::quoted(ECHOSLICED_PATH) +
                       " --set output.frame_file= --source '{type = \"tcp\", listen = "
                       "\"127.0.0.1:" +
                       port + "\"}'");
  EXPECT_EQ(result.exit_status, 2);
  EXPECT_THAT(result.output, HasSubstr("127.0.0.1:" + port));
  EXPECT_THAT(result.output, HasSubstr("--source"));
}

TEST(Echosliced, StreamsFramesOverTheRawFrameStreamWhoseScanTimeRangeAdvances) {
  testing::TempDir dir;
  ChildProcess daemon(daemon_args(dir, {"--set", "output.frame_stream=127.0.0.1:0"}),
                      dir / "log.txt");
  const auto status =
      status_when(dir, daemon, [](const json& s) { return s.contains("frame_stream"); });
  ASSERT_TRUE(status) << daemon.output();
  const std::string address = (*status)["frame_stream"]["address"];
  std::smatch match;
  ASSERT_TRUE(std::regex_match(address, match, std::regex(R"(127\.0\.0\.1:(\d+))"))) << address;
  testing::FrameStreamClient client(static_cast<std::uint16_t>(std::stoi(match[1])));
  ASSERT_TRUE(client.connected()) << client.error().message();
  const auto hello = client.read();
  ASSERT_TRUE(hello);
  EXPECT_EQ(hello->magic, "ESLH");
  EXPECT_EQ(hello->format, 1);  // JPEG by default

  // The synthetic default sends 10 pings a second and a frame is rendered only for new pings:
  // each frame shows a later newest ping than the one before.
  std::vector<testing::StreamMessage> frames;
  while (frames.size() < 4) {
    auto frame = client.read();
    ASSERT_TRUE(frame) << daemon.output();
    ASSERT_EQ(frame->magic, "ESLF");
    frames.push_back(std::move(*frame));
  }
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const auto& f = frames[i];
    EXPECT_EQ(f.width, 96u);
    EXPECT_EQ(f.height, 64u);
    EXPECT_EQ(f.format, 1);
    EXPECT_LE(f.oldest_scan_time_s, f.newest_scan_time_s);
    EXPECT_GE(f.scans, 1u);
    if (i > 0) {
      EXPECT_GT(f.number, frames[i - 1].number);
      EXPECT_GT(f.newest_scan_time_s, frames[i - 1].newest_scan_time_s);
    }
  }
  const auto file = dir / "stream.jpg";
  std::ofstream(file, std::ios::binary) << frames.back().payload;
  EXPECT_GT(lit_pixels(file, 96, 64), 50u);

  const auto counted = status_when(dir, daemon, [](const json& s) {
    return s["frame_stream"]["clients"] == 1 && s["frame_stream"]["frames_sent"].get<int>() >= 4;
  });
  EXPECT_TRUE(counted) << daemon.output();
  daemon.signal(SIGTERM);
  EXPECT_EQ(daemon.wait(30s), 0) << daemon.output();
  EXPECT_THAT(daemon.output(), HasSubstr("frame stream on 127.0.0.1:"));
}

TEST(Echosliced, HelpExplainsTheDefaultAndTheSignals) {
  const auto result = run_command(testing::quoted(ECHOSLICED_PATH) + " --help");
  EXPECT_EQ(result.exit_status, 0);
  EXPECT_THAT(result.output, HasSubstr("synthetic sonar survey"));
  EXPECT_THAT(result.output, HasSubstr("SIGTERM"));
  EXPECT_THAT(result.output, HasSubstr("--source"));
}

}  // namespace
}  // namespace echoslice
