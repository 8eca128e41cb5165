// FrameStreamServer in process, without a renderer: frames of known pixels published into the
// latest-frame slot by the test, read by real clients on loopback that parse the documented
// format themselves (tests/support/frame_stream_client.hpp); JPEG payloads decoded by
// OpenImageIO.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <optional>
#include <thread>
#include <vector>

#include <OpenImageIO/imagebuf.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <boost/asio.hpp>
#include <nlohmann/json.hpp>

#include "clients/frame_stream_client.hpp"
#include "echoslice/daemon/serve/frame_stream_server.hpp"
#include "fixtures/temp_dir.hpp"
#include "process/descriptor_exhaustion.hpp"
#include "reference/pattern_frame.hpp"

namespace echoslice::daemon {
namespace {

using echoslice::testing::FrameStreamClient;
using echoslice::testing::StreamMessage;
using echoslice::testing::TempDir;
using ::testing::HasSubstr;
using namespace std::chrono_literals;

constexpr std::uint32_t kWidth = 40;
constexpr std::uint32_t kHeight = 24;
constexpr std::uint8_t kJpeg = 1;  // the documented format codes
constexpr std::uint8_t kRgba = 2;

// The pattern with alpha by number too (RGBA8 must carry it; JPEG drops it).
std::shared_ptr<const Frame> pattern_frame(std::uint64_t number) {
  return testing::pattern_frame(number, {kWidth, kHeight, true, 10.25});
}

using testing::noise_frame;

FrameStreamConfig loopback_any_port(FramePixelFormat format = FramePixelFormat::Jpeg,
                                    std::uint32_t max_clients = 16) {
  FrameStreamConfig config;
  config.enabled = true;
  config.port = 0;
  config.format = format;
  config.max_clients = max_clients;
  return config;
}

std::string as_string(const std::vector<std::uint8_t>& bytes) {
  return {bytes.begin(), bytes.end()};
}

// The hello a client is sent first.
void expect_hello(FrameStreamClient& client, std::uint8_t format) {
  ASSERT_TRUE(client.connected()) << client.error().message();
  const auto hello = client.read();
  ASSERT_TRUE(hello);
  EXPECT_EQ(hello->magic, "ESLH");
  EXPECT_EQ(hello->version, 1);
  EXPECT_EQ(hello->format, format);
  EXPECT_THAT(hello->text, HasSubstr("echosliced"));
}

// Waits (up to 5 s) until `condition` holds for the server's status.
template <class F>
bool status_becomes(const FrameStreamServer& server, F&& condition) {
  for (int i = 0; i < 500; ++i) {
    if (condition(server.status())) return true;
    std::this_thread::sleep_for(10ms);
  }
  return false;
}

TEST(FrameStreamServer, SendsAHelloThenEachNewFrameAsJpegCloseToThePublishedImage) {
  TempDir dir;
  LatestFrame frames;
  FrameStreamServer server(loopback_any_port(), frames);
  FrameStreamClient client(server.port());
  expect_hello(client, kJpeg);
  std::uint64_t bytes_read = 0;
  for (std::uint64_t number = 1; number <= 3; ++number) {
    frames.publish(pattern_frame(number));
    const auto frame = client.read();
    ASSERT_TRUE(frame) << "frame " << number;
    bytes_read += frame->header_bytes + frame->payload.size();
    EXPECT_EQ(frame->magic, "ESLF");
    EXPECT_EQ(frame->version, 1);
    EXPECT_EQ(frame->number, number);
    EXPECT_EQ(frame->width, kWidth);
    EXPECT_EQ(frame->height, kHeight);
    EXPECT_EQ(frame->format, kJpeg);
    EXPECT_EQ(frame->scans, number + 2);
    EXPECT_EQ(frame->oldest_scan_time_s, 10.25);  // float64 on the wire: exact
    EXPECT_EQ(frame->newest_scan_time_s, 10.25 + static_cast<double>(number));

    const auto file = dir / "frame.jpg";
    std::ofstream(file, std::ios::binary) << frame->payload;
    OIIO::ImageBuf image(file.string());
    ASSERT_TRUE(image.read(0, 0, true, OIIO::TypeDesc::UINT8)) << image.geterror();
    ASSERT_EQ(image.spec().width, static_cast<int>(kWidth));
    ASSERT_EQ(image.spec().height, static_cast<int>(kHeight));
    ASSERT_EQ(image.spec().nchannels, 3);
    std::vector<std::uint8_t> decoded(std::size_t{3} * kWidth * kHeight);
    image.get_pixels(image.roi(), OIIO::TypeDesc::UINT8, decoded.data());
    // JPEG at quality 85 on a smooth gradient (4:2:0 chroma): mean error ≤ 3, max ≤ 24 per
    // channel, as for /frame.jpg (the same encoder).
    const auto reference = pattern_frame(number);
    const auto& expected = reference->image.pixels;
    double total = 0.0;
    int worst = 0;
    for (std::size_t i = 0; i < std::size_t{kWidth} * kHeight; ++i) {
      for (std::size_t c = 0; c < 3; ++c) {
        const int error = std::abs(int{decoded[3 * i + c]} - int{expected[4 * i + c]});
        total += error;
        worst = std::max(worst, error);
      }
    }
    EXPECT_LE(total / (3.0 * kWidth * kHeight), 3.0);
    EXPECT_LE(worst, 24);
  }
  EXPECT_TRUE(
      status_becomes(server, [](const FrameStreamStatus& s) { return s.frames_sent == 3; }));
  EXPECT_EQ(server.status().jpeg_encoded, 3u);
  EXPECT_EQ(server.status().clients, 1u);
  EXPECT_EQ(server.status().address, "127.0.0.1:" + std::to_string(server.port()));

  // The counters as the daemon's /status and /metrics show them.
  DaemonStatus status;
  status.frame_stream = server.status();
  const auto json = nlohmann::json::parse(status_json(status));
  EXPECT_EQ(json["frame_stream"]["frames_sent"], 3);
  EXPECT_EQ(json["frame_stream"]["bytes_sent"], bytes_read);  // headers and payloads, as read
  EXPECT_EQ(json["frame_stream"]["clients"], 1);
  const std::string metrics = metrics_text(status);
  EXPECT_THAT(metrics, HasSubstr("# TYPE echoslice_frame_stream_frames_sent_total counter\n"
                                 "echoslice_frame_stream_frames_sent_total 3\n"));
  EXPECT_THAT(metrics, HasSubstr("\nechoslice_frame_stream_clients 1\n"));
}

TEST(FrameStreamServer, SendsRgbaBitExactByConfigurationOrWhenAClientAsksForIt) {
  LatestFrame frames;
  FrameStreamServer raw(loopback_any_port(FramePixelFormat::Rgba8), frames);
  FrameStreamClient configured(raw.port());
  expect_hello(configured, kRgba);
  frames.publish(pattern_frame(1));
  const auto frame = configured.read();
  ASSERT_TRUE(frame);
  EXPECT_EQ(frame->format, kRgba);
  EXPECT_EQ(frame->payload, as_string(pattern_frame(1)->image.pixels));  // alpha included

  FrameStreamServer jpeg(loopback_any_port(FramePixelFormat::Jpeg), frames);
  FrameStreamClient asking(jpeg.port());
  expect_hello(asking, kJpeg);
  const auto current = asking.read();  // a new client is sent the newest frame at once
  ASSERT_TRUE(current);
  EXPECT_EQ(current->number, 1u);
  EXPECT_EQ(current->format, kJpeg);
  ASSERT_FALSE(asking.choose_format(kRgba));
  // The command takes effect once the server has read it: frames up to then may still be
  // JPEG, every one after the first RGBA8 frame is RGBA8.
  bool switched = false;
  for (std::uint64_t number = 2; number <= 12; ++number) {
    frames.publish(pattern_frame(number));
    const auto next = asking.read();
    ASSERT_TRUE(next) << "frame " << number;
    EXPECT_EQ(next->number, number);
    if (switched) {
      EXPECT_EQ(next->format, kRgba) << "frame " << number;
    }
    if (next->format == kRgba) {
      switched = true;
      EXPECT_EQ(next->payload, as_string(pattern_frame(number)->image.pixels));
    }
    std::this_thread::sleep_for(20ms);
  }
  EXPECT_TRUE(switched);
  EXPECT_EQ(jpeg.status().bad_commands, 0u);
}

TEST(FrameStreamServer, AClientThatNeverReadsSkipsFramesAndDoesNotHoldAnother) {
  LatestFrame frames;
  FrameStreamServer server(loopback_any_port(FramePixelFormat::Rgba8), frames);
  FrameStreamClient stalled(server.port(), 4096);  // a small receive window, and no reads
  FrameStreamClient reader(server.port());
  expect_hello(reader, kRgba);
  for (std::uint64_t number = 1; number <= 6; ++number) {
    const auto published = noise_frame(number);
    frames.publish(published);
    const auto frame = reader.read();  // every one, while `stalled` reads none
    ASSERT_TRUE(frame) << "frame " << number;
    EXPECT_EQ(frame->number, number);
    EXPECT_EQ(frame->payload.size(), published->image.pixels.size());
  }
  // The stalled client was sent the first frame (still in its socket buffers, mostly); once
  // it reads, it is sent the newest after that: frames in between were skipped, not queued.
  expect_hello(stalled, kRgba);
  std::vector<std::uint64_t> numbers;
  while (numbers.size() < 6 && (numbers.empty() || numbers.back() < 6)) {
    const auto frame = stalled.read();
    ASSERT_TRUE(frame);
    numbers.push_back(frame->number);
  }
  EXPECT_EQ(numbers.back(), 6u);
  EXPECT_LT(numbers.size(), 6u) << "no frame skipped: " << ::testing::PrintToString(numbers);
  EXPECT_TRUE(std::is_sorted(numbers.begin(), numbers.end()));
}

TEST(FrameStreamServer, RefusesClientsOverTheLimitAndClosesOnBytesThatAreNotACommand) {
  LatestFrame frames;
  FrameStreamServer server(loopback_any_port(FramePixelFormat::Jpeg, 2), frames);
  FrameStreamClient first(server.port());
  FrameStreamClient second(server.port());
  expect_hello(first, kJpeg);
  expect_hello(second, kJpeg);
  {
    FrameStreamClient third(server.port());
    const auto refused = third.read();
    ASSERT_TRUE(refused);
    EXPECT_EQ(refused->magic, "ESLE");
    EXPECT_THAT(refused->text, HasSubstr("too many clients (output.frame_stream_max_clients = 2)"));
    EXPECT_FALSE(third.read()) << "the connection stays open after the refusal";
  }
  EXPECT_EQ(server.status().refused_clients, 1u);
  EXPECT_EQ(server.status().clients, 2u);

  ASSERT_FALSE(second.send("GET / HTTP/1.1\r\n\r\n"));
  const auto error = second.read();
  ASSERT_TRUE(error);
  EXPECT_EQ(error->magic, "ESLE");
  EXPECT_THAT(error->text, HasSubstr("not a command: the first bytes are 47 45 54 20"));
  EXPECT_FALSE(second.read());
  EXPECT_TRUE(status_becomes(server, [](const FrameStreamStatus& s) { return s.clients == 1; }));
  EXPECT_EQ(server.status().bad_commands, 1u);

  ASSERT_FALSE(first.choose_format(7));
  const auto unknown = first.read();
  ASSERT_TRUE(unknown);
  EXPECT_EQ(unknown->magic, "ESLE");
  EXPECT_THAT(unknown->text, HasSubstr("pixel format 7 (known: 1 JPEG, 2 RGBA8)"));
  EXPECT_TRUE(status_becomes(server, [](const FrameStreamStatus& s) { return s.clients == 0; }));
  EXPECT_EQ(server.status().bad_commands, 2u);

  FrameStreamClient again(server.port());  // room again
  expect_hello(again, kJpeg);
}

TEST(FrameStreamServer, APortInUseIsAStartUpErrorNamingTheKeyAndAddress) {
  LatestFrame frames;
  FrameStreamServer first(loopback_any_port(), frames);
  FrameStreamConfig same = loopback_any_port();
  same.port = first.port();
  try {
    FrameStreamServer second(same, frames);
    ADD_FAILURE() << "a second server on port " << same.port;
  } catch (const std::runtime_error& error) {
    EXPECT_THAT(error.what(), HasSubstr("output.frame_stream: cannot listen on 127.0.0.1:" +
                                        std::to_string(same.port)));
  }
}

// A client that connects while the process is out of descriptors waits in the backlog; the
// acceptor pauses instead of spinning, and greets it once a descriptor frees.
TEST(FrameStreamServer, OutOfDescriptorsTheAcceptorPausesAndGreetsTheWaitingClientAfter) {
  ECHOSLICE_SKIP_WITHOUT_SPARE_DESCRIPTORS();
  LatestFrame frames;
  FrameStreamServer server(loopback_any_port(), frames);
  namespace asio = boost::asio;
  asio::io_context context;
  asio::ip::tcp::socket waiting(context);
  double cpu_share = 0.0;
  {
    testing::DescriptorExhaustion exhausted;
    exhausted.release(1);  // the client's socket: none left for the server to accept it
    waiting.connect({asio::ip::make_address("127.0.0.1"), server.port()});
    const double cpu_before = testing::process_cpu_seconds();
    std::this_thread::sleep_for(1s);
    cpu_share = testing::process_cpu_seconds() - cpu_before;
    EXPECT_EQ(server.status().clients, 0u);
  }
  EXPECT_LT(cpu_share, testing::kPausedAcceptCpuShare)
      << "CPU seconds in the 1 s descriptors were exhausted";
  ::timeval tv{5, 0};
  ::setsockopt(waiting.native_handle(), SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  char magic[4] = {};
  ASSERT_EQ(::recv(waiting.native_handle(), magic, 4, MSG_WAITALL), 4);
  EXPECT_EQ(std::string(magic, 4), "ESLH");
}

}  // namespace
}  // namespace echoslice::daemon
