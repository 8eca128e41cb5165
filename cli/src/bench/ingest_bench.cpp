// `echoslice bench ingest`: echosliced's pipeline in process — the TCP scan source, the
// bounded queue, the render thread storing and rendering — fed at full speed over loopback.

#include <chrono>
#include <cstdio>
#include <stdexcept>
#include <thread>
#include <utility>  // boost 1.74 asio needs std::exchange before it
#include <vector>

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <boost/asio.hpp>

#include "bench/bench_support.hpp"
#include "bench/ingest_bench.hpp"
#include "echoslice/daemon/config/daemon_config.hpp"
#include "echoslice/daemon/pipeline/live_daemon.hpp"
#include "echoslice/io/synthetic/synthetic_survey.hpp"
#include "echoslice/io/wire/wire_protocol.hpp"

namespace echoslice::cli {

// The daemon's pipeline and servers, benchmarked in process.
using namespace echoslice::daemon;

namespace {

namespace asio = boost::asio;
using Clock = std::chrono::steady_clock;

// Frames encoded beforehand (16 distinct scans, renumbered and re-timed), so the sender
// measures the link and the receiver, not the synthesis.
std::vector<std::vector<std::uint8_t>> encoded_frames(const BenchIngestOptions& options) {
  io::SyntheticOptions synthetic;
  synthetic.kind = io::SyntheticKind::Sonar;
  synthetic.pings = 16;
  synthetic.width = options.width;
  synthetic.height = options.height;
  synthetic.seed = 1;
  const io::SyntheticSurvey survey(synthetic);
  std::vector<io::Scan> distinct;
  for (std::uint32_t i = 0; i < 16; ++i) distinct.push_back(survey.scan(i));
  std::vector<std::vector<std::uint8_t>> frames;
  for (std::uint32_t i = 0; i < options.scans; ++i) {
    io::Scan scan = distinct[i % 16];
    scan.sequence = i;
    scan.timestamp_s = 1000.0 + 0.01 * i;
    frames.push_back(io::encode_scan(scan));
  }
  return frames;
}

}  // namespace

int run_bench_ingest(const BenchIngestOptions& options) {
  try {
    spdlog::set_level(spdlog::level::warn);  // the daemon's info lines are not the report
    const std::vector<std::vector<std::uint8_t>> frames = encoded_frames(options);
    std::uint64_t bytes = 0;
    for (const auto& f : frames) bytes += f.size();

    DaemonConfig config = default_daemon_config();
    config.render.capacity = 128;
    render::RenderSettings& settings = config.render.settings;
    settings = render::RenderSettings{};  // shaded, no outlines
    settings.width = 384;
    settings.height = 204;
    settings.planes = 128;
    config.sources.push_back({"bench ingest", TcpListenSource{"127.0.0.1", 0, {}}, std::nullopt});
    config.queue_capacity = options.queue;
    config.max_frame_rate_hz = options.max_frame_rate_hz;
    config.status_interval_s = 0.0;
    config.frame_file.clear();
    config.http.enabled = false;
    LiveDaemon daemon(config);
    const DaemonStatus before = daemon.snapshot();
    const std::uint16_t port = port_after_colon(before.sources.at(0).description);

    const auto start = Clock::now();
    std::thread sender([&] {
      asio::io_context io;
      asio::ip::tcp::socket socket(io);
      socket.connect({asio::ip::make_address("127.0.0.1"), port});
      for (const auto& f : frames) asio::write(socket, asio::buffer(f));
      socket.close();
    });
    // Done when every scan is in the store (or nothing moved for 10 s: a loss).
    DaemonStatus now = daemon.snapshot();
    auto last_progress = Clock::now();
    std::uint64_t last_stored = 0;
    while (now.stored + now.refused < options.scans &&
           Clock::now() - last_progress < std::chrono::seconds(10)) {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
      now = daemon.snapshot();
      if (now.stored != last_stored) {
        last_stored = now.stored;
        last_progress = Clock::now();
      }
    }
    const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
    sender.join();
    daemon.stop();
    const DaemonStatus after = daemon.snapshot();
    const std::uint64_t accepted = after.sources.at(0).accepted;
    fmt::print(
        "echoslice bench ingest — {} scans of {}×{} u8 over loopback TCP into echosliced's "
        "pipeline, {} (store of {}, queue of {}, {}×{} shaded frames of {} planes at most "
        "{:g} a second)\n",
        options.scans, options.width, options.height, after.renderer, *config.render.capacity,
        options.queue, settings.width, settings.height, *settings.planes,
        options.max_frame_rate_hz);
    fmt::print(
        "accepted {} of {} ({} lost), stored {} ({} of them superseded in the queue: evicted "
        "before any frame could show them), {:.0f} scans/s, {:.0f} MB/s; {} frames rendered "
        "meanwhile (last {:.0f} ms)\n",
        accepted, options.scans, options.scans - after.stored, after.stored, after.superseded,
        static_cast<double>(now.stored) / seconds, static_cast<double>(bytes) / 1e6 / seconds,
        now.frames, now.last_render_ms);
    return accepted == options.scans && after.stored == options.scans ? 0 : 1;
  } catch (const std::exception& error) {
    fmt::print(stderr, "echoslice bench ingest: {}\n", error.what());
    return 1;
  }
}

}  // namespace echoslice::cli
