// `echoslice bench stream` (stream_bench.hpp): the servers of the daemon in process, read by
// the clients of echoslice::client, as a native client or a third party reads them.

#include "bench/stream_bench.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>  // boost 1.74 asio needs std::exchange before it
#include <vector>

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <boost/asio.hpp>
#include <nlohmann/json.hpp>

#include "bench/bench_support.hpp"
#include "echoslice/client/frame_stream_reader.hpp"
#include "echoslice/client/mjpeg_reader.hpp"
#include "echoslice/daemon/config/daemon_config.hpp"
#include "echoslice/daemon/pipeline/latest_frame.hpp"
#include "echoslice/daemon/pipeline/live_daemon.hpp"
#include "echoslice/daemon/pipeline/servers.hpp"
#include "echoslice/daemon/serve/frame_encoder.hpp"
#include "echoslice/daemon/serve/frame_stream_server.hpp"
#include "echoslice/daemon/serve/http_server.hpp"
#include "echoslice/io/synthetic/synthetic_survey.hpp"
#include "echoslice/io/wire/wire_protocol.hpp"
#include "echoslice/render/headless_context.hpp"
#include "echoslice/render/volume_renderer.hpp"

namespace echoslice::cli {

// The daemon's pipeline and servers, benchmarked in process.
using namespace echoslice::daemon;

namespace {

namespace asio = boost::asio;
using asio::ip::tcp;
using Clock = std::chrono::steady_clock;

// One clock for the sender's scan times and the clients' arrivals: both are in this process.
const Clock::time_point kEpoch = Clock::now();
double now_s() { return std::chrono::duration<double>(Clock::now() - kEpoch).count(); }

template <class F>
double median_ms(std::uint32_t repeats, F&& once) {
  once();  // warm-up
  std::vector<double> times;
  for (std::uint32_t i = 0; i < repeats; ++i) {
    const auto start = Clock::now();
    once();
    times.push_back(std::chrono::duration<double, std::milli>(Clock::now() - start).count());
  }
  std::sort(times.begin(), times.end());
  return times[times.size() / 2];
}

// Nearest rank, of a sorted list.
double percentile(const std::vector<double>& sorted, double p) {
  if (sorted.empty()) return 0.0;
  const auto rank =
      static_cast<std::size_t>(std::ceil(p / 100.0 * static_cast<double>(sorted.size())));
  return sorted[std::min(sorted.size() - 1, rank == 0 ? 0 : rank - 1)];
}

// When a client had a frame, and the newest scan time it shows.
struct Arrival {
  double at_s;
  double newest_scan_time_s;
};

// Waiting for a frame is the daemon's pace, not the network's: a renderer on llvmpipe may show
// nothing new for seconds, so a deadline only catches a stalled server.
constexpr std::chrono::milliseconds kReadDeadline{120000};

// A client reading frames (echoslice::client) until the server closes the connection.
class Reader {
 public:
  virtual ~Reader() = default;
  // The next frame's arrival; nothing once the connection ended. Throws when the stream broke
  // otherwise (a deadline, bytes that break the protocol).
  virtual std::optional<Arrival> next() = 0;
  std::uint64_t bytes = 0;

 protected:
  template <class R>
  static R connected(client::Result<R> reader) {
    if (!reader) throw std::runtime_error(reader.error().message);
    return std::move(reader).value();
  }
  static std::nullopt_t ended(const client::ClientError& error) {
    if (!client::connection_ended(error.code)) throw std::runtime_error(error.message);
    return std::nullopt;
  }
};

// GET /stream.mjpg; each part's X-Scan-Time-Range gives the newest scan time.
class MjpegArrivals : public Reader {
 public:
  explicit MjpegArrivals(std::uint16_t port)
      : reader_(connected(client::MjpegReader::connect("127.0.0.1", port, options()))) {}

  std::optional<Arrival> next() override {
    if (auto read = reader_.next_part(part_); !read) return ended(read.error());
    if (!part_.newest_scan_time_s) throw std::runtime_error("MJPEG part without X-Scan-Time-Range");
    bytes += part_.wire_bytes;
    return Arrival{now_s(), *part_.newest_scan_time_s};
  }

 private:
  static client::MjpegOptions options() {
    client::MjpegOptions o;
    o.deadline = kReadDeadline;
    return o;
  }
  client::MjpegReader reader_;
  client::MjpegPart part_;
};

// The raw frame stream; only frames in `format` count.
class RawArrivals : public Reader {
 public:
  RawArrivals(std::uint16_t port, client::PixelFormat format)
      : reader_(connected(client::FrameStreamReader::connect("127.0.0.1", port, options()))),
        format_(format) {
    if (reader_.hello().format != format) {
      if (auto chosen = reader_.choose_format(format); !chosen) {
        throw std::runtime_error(chosen.error().message);
      }
    }
  }

  std::optional<Arrival> next() override {
    for (;;) {
      auto header = reader_.next_frame(payload_);
      if (!header) return ended(header.error());
      bytes += client::kFrameHeaderBytes + payload_.size();
      if (header->format == format_) return Arrival{now_s(), header->newest_scan_time_s};
    }
  }

 private:
  static client::FrameStreamOptions options() {
    client::FrameStreamOptions o;
    o.deadline = kReadDeadline;
    return o;
  }
  client::FrameStreamReader reader_;
  client::PixelFormat format_;
  std::vector<std::uint8_t> payload_;
};

// Readers on their own threads, each recording its arrivals until its connection ends.
class ReaderThreads {
 public:
  void add(std::unique_ptr<Reader> reader) {
    auto& slot = slots_.emplace_back(std::make_unique<Slot>());
    slot->reader = std::move(reader);
    slot->thread = std::thread([s = slot.get()] {
      try {
        while (auto arrival = s->reader->next()) s->arrivals.push_back(*arrival);
      } catch (const std::exception& error) {
        s->error = error.what();
      }
    });
  }
  // After the servers closed the connections.
  void join() {
    for (auto& slot : slots_) slot->thread.join();
    for (auto& slot : slots_) {
      if (!slot->error.empty()) throw std::runtime_error(slot->error);
    }
  }
  std::size_t size() const { return slots_.size(); }
  const std::vector<Arrival>& arrivals(std::size_t i) const { return slots_[i]->arrivals; }
  std::uint64_t bytes(std::size_t i) const { return slots_[i]->reader->bytes; }

 private:
  struct Slot {
    std::unique_ptr<Reader> reader;
    std::vector<Arrival> arrivals;
    std::string error;
    std::thread thread;
  };
  std::vector<std::unique_ptr<Slot>> slots_;
};

struct Delivery {
  std::string name;
  std::uint32_t clients = 0;
  double mean_fps = 0.0;  // per client
  double min_fps = 0.0;
  double megabytes_per_s = 0.0;  // all clients
};

enum class Way { Mjpeg, RawJpeg, RawRgba };

// Frames published at `offered_hz` for `seconds` into servers of their own; each client's
// frames counted over the window.
Delivery deliver(const BenchStreamOptions& options, const io::RgbaImage& image, Way way,
                 std::uint32_t clients) {
  LatestFrame frames;
  HttpConfig http;
  http.port = 0;
  http.max_clients = 4096;
  FrameStreamConfig raw;
  raw.enabled = true;
  raw.port = 0;
  raw.max_clients = 1024;
  std::optional<HttpServer> http_server;
  std::optional<FrameStreamServer> raw_server;
  if (way == Way::Mjpeg) {
    http_server.emplace(http, frames, [] { return DaemonStatus{}; });
  } else {
    raw_server.emplace(raw, frames);
  }
  ReaderThreads readers;
  for (std::uint32_t c = 0; c < clients; ++c) {
    if (way == Way::Mjpeg) {
      readers.add(std::make_unique<MjpegArrivals>(http_server->port()));
    } else {
      readers.add(std::make_unique<RawArrivals>(
          raw_server->port(),
          way == Way::RawJpeg ? client::PixelFormat::Jpeg : client::PixelFormat::Rgba8));
    }
  }
  const auto period = std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(1.0 / options.offered_hz));
  const double start = now_s() + 0.5;  // after the first frames reached everyone
  const double stop = start + options.delivery_s;
  std::uint64_t number = 0;
  auto next = Clock::now();
  while (now_s() < stop + 0.2) {
    auto frame = std::make_shared<Frame>();
    frame->number = ++number;
    frame->image = image;
    frame->newest_scan_time_s = now_s();
    frames.publish(std::move(frame));
    next += period;
    std::this_thread::sleep_until(next);
  }
  // Destroyed, not only stopped: their sockets close, and the readers see the end.
  http_server.reset();
  raw_server.reset();
  readers.join();
  Delivery d;
  d.name = way == Way::Mjpeg     ? "MJPEG over HTTP"
           : way == Way::RawJpeg ? "raw stream, JPEG"
                                 : "raw stream, RGBA8";
  d.clients = clients;
  d.min_fps = 1e30;
  double bytes = 0.0;
  for (std::size_t i = 0; i < readers.size(); ++i) {
    const auto& a = readers.arrivals(i);
    const auto in_window = std::count_if(
        a.begin(), a.end(), [&](const Arrival& x) { return x.at_s >= start && x.at_s < stop; });
    const double fps = static_cast<double>(in_window) / options.delivery_s;
    d.mean_fps += fps / static_cast<double>(clients);
    d.min_fps = std::min(d.min_fps, fps);
    bytes += static_cast<double>(readers.bytes(i));
  }
  d.megabytes_per_s = bytes / 1e6 / (stop + 0.7 - start);  // roughly: bytes over the whole run
  return d;
}

struct Latency {
  std::string name;
  std::uint64_t scans = 0;      // scans a delivered frame showed
  std::uint64_t not_shown = 0;  // sent but no frame showed them before the end
  double p50_ms = 0.0;
  double p99_ms = 0.0;
  double max_ms = 0.0;
};

Latency latency_of(const std::string& name, const std::vector<double>& sent_s,
                   const std::vector<Arrival>& arrivals) {
  Latency l;
  l.name = name;
  std::vector<double> ms;
  std::size_t a = 0;
  for (const double sent : sent_s) {
    // X-Scan-Time-Range has 6 decimals: a frame showing the scan may say up to 0.5 µs less.
    while (a < arrivals.size() && arrivals[a].newest_scan_time_s < sent - 0.5e-6) ++a;
    if (a == arrivals.size()) {
      ++l.not_shown;
      continue;
    }
    ms.push_back(1e3 * (arrivals[a].at_s - sent));
  }
  std::sort(ms.begin(), ms.end());
  l.scans = ms.size();
  l.p50_ms = percentile(ms, 50);
  l.p99_ms = percentile(ms, 99);
  l.max_ms = ms.empty() ? 0.0 : ms.back();
  return l;
}

// Render-thread time per frame, synchronous readback against the pixel buffer objects, side
// by side (alternating, so that drift hits both): the render thread is blocked for render()
// in the one, for render_async() and then collect_frame() of a finished frame in the other.
struct Readback {
  double sync_ms = 0.0;           // render(): draw + glReadPixels into memory
  double async_start_ms = 0.0;    // render_async(): draw + glReadPixels into a PBO
  double async_collect_ms = 0.0;  // collect_frame() once frame_ready()
  double async_ready_ms = 0.0;    // from render_async()'s return until frame_ready()
  double pipelined_ms = 0.0;      // per step, two in flight: render_async, collect the older
  bool identical = true;          // the async frames equal the sync ones
};

Readback measure_readback(const BenchStreamOptions& options, std::string& renderer_name) {
  auto context = render::HeadlessContext::create();
  renderer_name = context->renderer();
  io::SyntheticOptions synthetic;
  synthetic.kind = io::SyntheticKind::Sonar;
  synthetic.pings = 128;
  synthetic.seed = 1;
  const io::SyntheticSurvey survey(synthetic);
  // A second renderer of the same store keeps two frames in flight, its steps alternating
  // with the first's frames.
  render::VolumeRenderer renderer(128);
  render::VolumeRenderer pipelined(128);
  for (std::uint32_t i = 0; i < synthetic.pings; ++i) {
    if (!renderer.insert(survey.scan(i)) || !pipelined.insert(survey.scan(i))) {
      throw std::runtime_error("the store refused a scan");
    }
  }
  render::RenderSettings settings;
  settings.width = options.width;
  settings.height = options.height;
  settings.planes = options.planes;
  const auto ms_since = [](Clock::time_point t) {
    return std::chrono::duration<double, std::milli>(Clock::now() - t).count();
  };
  io::RgbaImage sync = renderer.render(settings);  // warm-up of both paths
  renderer.render_async(settings);
  (void)renderer.collect_frame();
  pipelined.render_async(settings);
  std::vector<double> sync_ms, start_ms, collect_ms, ready_ms, pipelined_ms;
  Readback r;
  for (std::uint32_t i = 0; i < options.readback_frames; ++i) {
    auto t = Clock::now();
    sync = renderer.render(settings);
    sync_ms.push_back(ms_since(t));
    t = Clock::now();
    renderer.render_async(settings);
    start_ms.push_back(ms_since(t));
    t = Clock::now();
    while (!renderer.frame_ready()) std::this_thread::sleep_for(std::chrono::microseconds(200));
    ready_ms.push_back(ms_since(t));
    t = Clock::now();
    const auto frame = renderer.collect_frame();
    collect_ms.push_back(ms_since(t));
    r.identical = r.identical && frame && frame->pixels == sync.pixels;
    // One step of the pipeline: the next frame started, the older of the two collected.
    t = Clock::now();
    pipelined.render_async(settings);
    const auto older = pipelined.collect_frame();
    pipelined_ms.push_back(ms_since(t));
    r.identical = r.identical && older && older->pixels == sync.pixels;
  }
  (void)pipelined.collect_frame();
  const auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
  };
  r.sync_ms = median(sync_ms);
  r.async_start_ms = median(start_ms);
  r.async_collect_ms = median(collect_ms);
  r.async_ready_ms = median(ready_ms);
  r.pipelined_ms = median(pipelined_ms);
  return r;
}

}  // namespace

int run_bench_stream(const BenchStreamOptions& options) {
  try {
    spdlog::set_level(spdlog::level::warn);  // the daemon's info lines are not the report
    nlohmann::json report;

    // Scan-to-frame latency: an echosliced in process, fed over loopback TCP.
    DaemonConfig config = default_daemon_config();
    config.render.capacity = 128;
    config.render.settings.width = options.width;
    config.render.settings.height = options.height;
    config.render.settings.planes = options.planes;
    config.sources.push_back({"bench stream", TcpListenSource{"127.0.0.1", 0, {}}, std::nullopt});
    config.max_frame_rate_hz = options.max_frame_rate_hz;
    config.status_interval_s = 0.0;
    config.frame_file.clear();
    config.http.port = 0;
    config.frame_stream.enabled = true;
    config.frame_stream.port = 0;
    std::vector<double> sent_s;
    Latency mjpeg_latency, raw_latency;
    DaemonStatus after;
    io::RgbaImage image;
    std::string renderer;
    {
      auto daemon_owner = std::make_unique<LiveDaemon>(config);
      LiveDaemon& daemon = *daemon_owner;
      start_servers(daemon);  // the MJPEG and frame-stream servers the readers connect to
      const DaemonStatus status = daemon.snapshot();
      renderer = status.renderer;
      ReaderThreads readers;
      readers.add(std::make_unique<MjpegArrivals>(
          port_after_colon(status.http->url.substr(0, status.http->url.size() - 1))));
      readers.add(std::make_unique<RawArrivals>(port_after_colon(status.frame_stream->address),
                                                client::PixelFormat::Jpeg));
      io::SyntheticOptions synthetic;
      synthetic.kind = io::SyntheticKind::Sonar;
      synthetic.pings = static_cast<std::uint32_t>(options.latency_s * options.scan_rate_hz) + 1;
      const io::SyntheticSurvey survey(synthetic);
      asio::io_context io;
      tcp::socket sender(io);
      sender.connect({asio::ip::make_address("127.0.0.1"),
                      port_after_colon(status.sources.at(0).description)});
      sender.set_option(tcp::no_delay(true));
      const auto period = std::chrono::duration_cast<Clock::duration>(
          std::chrono::duration<double>(1.0 / options.scan_rate_hz));
      auto next = Clock::now();
      for (std::uint32_t i = 0; i + 1 < synthetic.pings; ++i) {
        io::Scan scan = survey.scan(i);
        scan.sequence = i;
        scan.timestamp_s = now_s();  // the send time is the scan's time: one clock
        sent_s.push_back(scan.timestamp_s);
        asio::write(sender, asio::buffer(io::encode_scan(scan)));
        next += period;
        std::this_thread::sleep_until(next);
      }
      // The last scans' frames: up to a few renders more.
      const double last = sent_s.back();
      for (int i = 0; i < 100 && daemon.frames().latest() &&
                      daemon.frames().latest()->newest_scan_time_s < last;
           ++i) {
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(300));
      after = daemon.snapshot();
      if (const auto latest = daemon.frames().latest()) image = latest->image;
      daemon_owner.reset();  // its servers' sockets close: the readers see the end
      readers.join();
      mjpeg_latency = latency_of("MJPEG over HTTP", sent_s, readers.arrivals(0));
      raw_latency = latency_of("raw stream, JPEG", sent_s, readers.arrivals(1));
    }
    if (image.pixels.empty()) throw std::runtime_error("the daemon rendered no frame");

    // Encoding, of the last frame the daemon rendered.
    std::size_t jpeg_bytes = 0, png_bytes = 0;
    const double jpeg_ms =
        median_ms(options.repeats, [&] { jpeg_bytes = encode_jpeg(image, 85).value().size(); });
    const double png_ms = median_ms(std::max(1u, options.repeats / 5),
                                    [&] { png_bytes = encode_png(image).value().size(); });

    std::vector<Delivery> deliveries;
    deliveries.push_back(deliver(options, image, Way::Mjpeg, 1));
    deliveries.push_back(deliver(options, image, Way::Mjpeg, options.many_clients));
    deliveries.push_back(deliver(options, image, Way::RawJpeg, 1));
    deliveries.push_back(deliver(options, image, Way::RawJpeg, options.many_clients));
    deliveries.push_back(deliver(options, image, Way::RawRgba, 1));
    deliveries.push_back(deliver(options, image, Way::RawRgba, options.many_clients));

    std::string readback_renderer;
    const Readback readback = measure_readback(options, readback_renderer);

    const double period_ms = 1e3 / options.max_frame_rate_hz;
    const double goal_ms = period_ms + jpeg_ms;
    fmt::print("echoslice bench stream — {}×{} frames, {}\n", options.width, options.height,
               renderer);
    fmt::print("encode (median of {}): JPEG q85 {:.2f} ms ({} bytes), PNG {:.2f} ms ({} bytes)\n",
               options.repeats, jpeg_ms, jpeg_bytes, png_ms, png_bytes);
    fmt::print("\ndelivery: frames published at {:g}/s for {:g} s, loopback\n", options.offered_hz,
               options.delivery_s);
    fmt::print("  {:<20} {:>7} {:>16} {:>14} {:>10}\n", "way", "clients", "frames/s/client",
               "slowest client", "MB/s all");
    report["delivery"] = nlohmann::json::array();
    for (const Delivery& d : deliveries) {
      fmt::print("  {:<20} {:>7} {:>16.1f} {:>14.1f} {:>10.1f}\n", d.name, d.clients, d.mean_fps,
                 d.min_fps, d.megabytes_per_s);
      report["delivery"].push_back({{"way", d.name},
                                    {"clients", d.clients},
                                    {"frames_per_s_per_client", d.mean_fps},
                                    {"slowest_client_frames_per_s", d.min_fps},
                                    {"megabytes_per_s", d.megabytes_per_s}});
    }
    fmt::print(
        "\nscan-to-frame latency: {} scans at {:g}/s over loopback TCP into echosliced (store of "
        "128, {} planes, "
        "frames at most {:g}/s); {} frames rendered, last {:.0f} ms\n",
        sent_s.size(), options.scan_rate_hz, options.planes, options.max_frame_rate_hz,
        after.frames, after.last_render_ms);
    fmt::print("  goal: p99 ≤ one frame period + one JPEG encode = {:.0f} + {:.1f} = {:.1f} ms\n",
               period_ms, jpeg_ms, goal_ms);
    fmt::print("  {:<20} {:>6} {:>9} {:>9} {:>9} {:>9}  {}\n", "way", "scans", "not shown",
               "p50 ms", "p99 ms", "max ms", "goal");
    report["latency"] = nlohmann::json::array();
    for (const Latency& l : {mjpeg_latency, raw_latency}) {
      fmt::print("  {:<20} {:>6} {:>9} {:>9.1f} {:>9.1f} {:>9.1f}  {}\n", l.name, l.scans,
                 l.not_shown, l.p50_ms, l.p99_ms, l.max_ms, l.p99_ms <= goal_ms ? "met" : "missed");
      report["latency"].push_back({{"way", l.name},
                                   {"scans", l.scans},
                                   {"not_shown", l.not_shown},
                                   {"p50_ms", l.p50_ms},
                                   {"p99_ms", l.p99_ms},
                                   {"max_ms", l.max_ms},
                                   {"goal_ms", goal_ms},
                                   {"met", l.p99_ms <= goal_ms}});
    }
    fmt::print(
        "\nreadback, render-thread ms per frame (median of {}, the rows alternating; 128 pings of "
        "45×256, "
        "{} "
        "planes):\n",
        options.readback_frames, options.planes);
    fmt::print("  sync   render() (draw + glReadPixels to memory)          {:8.2f}\n",
               readback.sync_ms);
    fmt::print("  async  render_async() (draw + glReadPixels to a PBO)     {:8.2f}\n",
               readback.async_start_ms);
    fmt::print("  async  then until frame_ready() (not the thread's time)  {:8.2f}\n",
               readback.async_ready_ms);
    fmt::print("  async  collect_frame() of a ready frame                  {:8.2f}\n",
               readback.async_collect_ms);
    fmt::print(
        "  async  start + collect                                   {:8.2f}  ({:+.1f} % against "
        "sync)\n",
        readback.async_start_ms + readback.async_collect_ms,
        100.0 * ((readback.async_start_ms + readback.async_collect_ms) / readback.sync_ms - 1.0));
    fmt::print("  async  pipelined step (start one, collect the older)     {:8.2f}\n",
               readback.pipelined_ms);
    fmt::print("  async frames identical to the sync ones: {}\n",
               readback.identical ? "yes" : "NO");
    report["readback"] = {{"frames", options.readback_frames},
                          {"planes", options.planes},
                          {"sync_ms", readback.sync_ms},
                          {"async_start_ms", readback.async_start_ms},
                          {"async_until_ready_ms", readback.async_ready_ms},
                          {"async_collect_ms", readback.async_collect_ms},
                          {"async_pipelined_ms", readback.pipelined_ms},
                          {"identical", readback.identical}};
    report["width"] = options.width;
    report["height"] = options.height;
    report["renderer"] = renderer;
    report["encode"] = {{"jpeg_ms_median", jpeg_ms},
                        {"jpeg_bytes", jpeg_bytes},
                        {"png_ms_median", png_ms},
                        {"png_bytes", png_bytes}};
    report["latency_setup"] = {{"planes", options.planes},
                               {"scan_rate_hz", options.scan_rate_hz},
                               {"max_frame_rate_hz", options.max_frame_rate_hz},
                               {"frames_rendered", after.frames},
                               {"last_render_ms", after.last_render_ms}};
    if (options.json) {
      std::ofstream out(*options.json);
      out << report.dump(2) << "\n";
      if (!out) {
        fmt::print(stderr, "echoslice bench stream: {}: cannot write the report\n",
                   options.json->string());
        return 1;
      }
    } else {
      fmt::print("{}\n", report.dump());
    }
    return readback.identical ? 0 : 1;
  } catch (const std::exception& error) {
    fmt::print(stderr, "echoslice bench stream: {}\n", error.what());
    return 1;
  }
}

}  // namespace echoslice::cli
