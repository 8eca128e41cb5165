// Daemon configuration: its sections beside the render keys in one file, --set and --source,
// and errors that name the file, line and key and say what is accepted.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "config_error.hpp"
#include "echoslice/daemon/config/daemon_config.hpp"
#include "fixtures/temp_dir.hpp"

namespace echoslice::daemon {
namespace {

using echoslice::testing::TempDir;
using echoslice::testing::write_file;
using ::testing::HasSubstr;

TEST(DaemonConfig, ShippedConfigurationRunsTheSyntheticDefaultWithAStoreOf256) {
  DaemonConfig config = default_daemon_config();
  apply_daemon_config_file(ECHOSLICE_CONFIG_DIR "/echoslice.toml", config);
  EXPECT_TRUE(config.sources.empty());  // none configured: the synthetic survey
  EXPECT_EQ(config.render.capacity, 256u);
  EXPECT_EQ(config.queue_capacity, 256u);
  EXPECT_EQ(config.max_frame_rate_hz, 10.0);
  EXPECT_EQ(config.render.settings.width, 768u);  // the render keys of the same file
}

TEST(DaemonConfig, SourcesAreReadFromTablesWithPathsRelativeToTheFile) {
  TempDir dir;
  const auto file = dir / "etc" / "d.toml";
  std::filesystem::create_directories(dir / "etc");
  write_file(file, R"(
[daemon]
max_frame_rate_hz = 4
[output]
frame_file = "frames/latest.png"
[[source]]
type = "tcp"
listen = "0.0.0.0:6000"
max_connections = 8
idle_timeout_s = 0
[[source]]
type = "replay"
path = "../surveys/line3"
speed = 2.5
loop = true
[[source]]
type = "watch"
directory = "/data/incoming"
existing = false
[[source]]
type = "synthetic"
kind = "ultrasound"
rate_hz = 30
filter = {angle_step_deg = 10, length = 3}
[[source]]
type = "tcp"
connect = "sonar-pc.local:7000"
reconnect_s = 0.5
[[source]]
type = "udp"
listen = "0.0.0.0:5601"
reassembly_timeout_s = 0.25
max_reassembly_bytes_per_sender = 1000000
max_reassembly_bytes = 3000000
[[source]]
type = "usb"
device = "04b4:00f1"
serial = "A1"
endpoint = 0x82
[[source]]
type = "igtl"
connect = "plus-pc"
transform_device = "ImageToReference"
clip = [10, 20, 300, 200]
[scan]
max_width = 512
)");
  DaemonConfig config = default_daemon_config();
  apply_daemon_config_file(file, config);
  EXPECT_EQ(config.max_frame_rate_hz, 4.0);
  EXPECT_EQ(config.frame_file, "frames/latest.png");  // the working directory's
  ASSERT_EQ(config.sources.size(), 8u);
  const auto& tcp = std::get<TcpListenSource>(config.sources[0].settings);
  EXPECT_EQ(tcp.address, "0.0.0.0");
  EXPECT_EQ(tcp.port, 6000);
  EXPECT_EQ(tcp.options.max_connections, 8u);
  EXPECT_EQ(tcp.options.idle_timeout_s, 0.0);
  EXPECT_THAT(config.sources[0].origin, HasSubstr("d.toml:6"));
  const auto& replay = std::get<ReplaySourceConfig>(config.sources[1].settings);
  EXPECT_EQ(replay.path, dir / "etc" / "../surveys/line3");
  EXPECT_EQ(replay.options.speed, 2.5);
  EXPECT_TRUE(replay.options.loop);
  const auto& watch = std::get<WatchSourceConfig>(config.sources[2].settings);
  EXPECT_EQ(watch.directory, "/data/incoming");
  EXPECT_FALSE(watch.options.ingest_existing);
  const auto& synthetic = std::get<SyntheticSourceConfig>(config.sources[3].settings);
  EXPECT_EQ(synthetic.options.kind, io::SyntheticKind::Ultrasound);
  EXPECT_EQ(synthetic.options.rate_hz, 30.0);
  ASSERT_TRUE(config.sources[3].filter);
  EXPECT_EQ(config.sources[3].filter->angle_step_deg, 10.0);
  EXPECT_EQ(config.sources[3].filter->length, 3u);
  EXPECT_EQ(config.sources[3].filter->samples, 5u);  // the default
  EXPECT_FALSE(config.sources[0].filter);
  const auto& client = std::get<TcpConnectSource>(config.sources[4].settings);
  EXPECT_EQ(client.options.host, "sonar-pc.local");
  EXPECT_EQ(client.options.port, 7000);
  EXPECT_EQ(client.options.reconnect_interval, std::chrono::milliseconds(500));
  const auto& udp = std::get<UdpListenSource>(config.sources[5].settings);
  EXPECT_EQ(udp.port, 5601);
  EXPECT_EQ(udp.options.reassembly.timeout_s, 0.25);
  EXPECT_EQ(udp.options.reassembly.max_bytes_per_sender, 1000000u);
  EXPECT_EQ(udp.options.reassembly.max_bytes, 3000000u);
  const auto& usb = std::get<UsbSourceConfig>(config.sources[6].settings);
  EXPECT_EQ(usb.options.device, (io::UsbDeviceId{0x04b4, 0x00f1}));
  EXPECT_EQ(usb.options.serial, "A1");
  EXPECT_EQ(usb.options.endpoint, 0x82);
  const auto& igtl = std::get<IgtlSourceConfig>(config.sources[7].settings);
  EXPECT_EQ(igtl.options.host, "plus-pc");
  EXPECT_EQ(igtl.options.port, 18944);  // PlusServer's
  EXPECT_EQ(igtl.options.image_device, "Image_Reference");
  EXPECT_EQ(igtl.options.transform_device, "ImageToReference");
  EXPECT_EQ(igtl.options.valid_extent, (io::PixelRect{10, 20, 300, 200}));
  EXPECT_EQ(igtl.options.modality, io::Modality::Ultrasound);  // IMAGE carries none
  EXPECT_EQ(config.render.limits.max_width, 512u);
  EXPECT_EQ(config.decoder.scan.max_width, 512u);  // the wire decoder validates with them
}

// The limits' keys belong to the sources they limit, and name themselves when wrong.
TEST(DaemonConfig, ConnectionAndReassemblyLimitsAreCheckedWhereTheyBelong) {
  DaemonConfig config = default_daemon_config();
  EXPECT_THAT(error_of([&] {
                add_daemon_source(R"({type = "tcp", connect = "a:1", max_connections = 4})",
                                  config);
              }),
              HasSubstr("source.max_connections: only for a source that listens"));
  EXPECT_THAT(error_of([&] {
                add_daemon_source(R"({type = "tcp", listen = "127.0.0.1:1", max_connections = 0})",
                                  config);
              }),
              HasSubstr("source.max_connections: must be an integer from 1 to 65536"));
  EXPECT_THAT(error_of([&] {
                add_daemon_source(R"({type = "tcp", listen = "127.0.0.1:1", idle_timeout_s = -1})",
                                  config);
              }),
              HasSubstr("source.idle_timeout_s"));
  EXPECT_THAT(error_of([&] {
                add_daemon_source(
                    R"({type = "udp", listen = "127.0.0.1:1", max_reassembly_bytes = "lots"})",
                    config);
              }),
              HasSubstr("source.max_reassembly_bytes: must be an integer"));
  // The keys the documents once named do not exist: the real ones are the source's.
  EXPECT_THAT(error_of([&] { apply_daemon_override("ingest.udp_reassembly_timeout_s=1", config); }),
              HasSubstr("ingest.udp_reassembly_timeout_s"));
}

TEST(DaemonConfig, OverridesReachDaemonAndRenderKeysAlike) {
  DaemonConfig config = default_daemon_config();
  apply_daemon_override("ingest.queue_capacity=8", config);
  apply_daemon_override("output.frame_file=", config);
  apply_daemon_override("render.width=320", config);
  add_daemon_source(R"({type = "tcp", listen = "[::1]:5700"})", config);
  EXPECT_EQ(config.queue_capacity, 8u);
  EXPECT_TRUE(config.frame_file.empty());
  EXPECT_EQ(config.render.settings.width, 320u);
  ASSERT_EQ(config.sources.size(), 1u);
  EXPECT_EQ(std::get<TcpListenSource>(config.sources[0].settings).address, "::1");
}

// Found by fuzz_daemon_config: an integer key given a float beyond int64 (4e70) was converted
// to an integer before its type was checked — undefined behaviour (UBSan) in toml++.
TEST(DaemonConfig, AHugeFloatWhereAnIntegerBelongsIsRefusedNotConverted) {
  DaemonConfig config = default_daemon_config();
  for (const char* assignment :
       {"render.width=4e70", "http.max_clients=-4e70", "render.skip=1e19"}) {
    EXPECT_THAT(error_of([&] { apply_daemon_override(assignment, config); }),
                ::testing::HasSubstr("must be an integer"))
        << assignment;
  }
}

// Found by fuzz_daemon_config: an integer a double cannot hold exactly (beyond 2^53) where a
// real number belongs threw std::bad_optional_access instead of being checked.
TEST(DaemonConfig, AnIntegerBeyondWhatADoubleHoldsExactlyIsCheckedAsANumber) {
  TempDir dir;
  DaemonConfig config = default_daemon_config();
  const auto file = dir / "big.toml";
  write_file(file, "[light]\ntilt = 8666660000000000000\n");
  EXPECT_THAT(error_of([&] { apply_daemon_config_file(file, config); }),
              HasSubstr("big.toml:2: light.tilt:"));
  write_file(file, "[camera]\neye = [9007199254740993, 0, 0]\ntarget = [0, 0, 0]\n");
  apply_daemon_config_file(file, config);
  ASSERT_TRUE(config.render.settings.camera);
  EXPECT_EQ(config.render.settings.camera->eye.x, 9007199254740992.0);
}

TEST(DaemonConfig, AnIgtlSourceStampsTheModalityItIsGiven) {
  TempDir dir;
  DaemonConfig config = default_daemon_config();
  const auto file = dir / "igtl.toml";
  write_file(file, "[[source]]\ntype = \"igtl\"\nmodality = \"sonar\"\n");
  apply_daemon_config_file(file, config);
  ASSERT_EQ(config.sources.size(), 1u);
  EXPECT_EQ(std::get<IgtlSourceConfig>(config.sources[0].settings).options.modality,
            io::Modality::Sonar);
  add_daemon_source(R"({type = "igtl", modality = "other"})", config);
  EXPECT_EQ(std::get<IgtlSourceConfig>(config.sources.back().settings).options.modality,
            io::Modality::Other);

  write_file(file, "[[source]]\ntype = \"igtl\"\n\nmodality = \"Ultrasound\"\n");
  EXPECT_THAT(error_of([&] { apply_daemon_config_file(file, config); }),
              HasSubstr("igtl.toml:4: source.modality: is \"Ultrasound\" (must be \"ultrasound\", "
                        "\"sonar\", \"other\" or \"unknown\")"));
  EXPECT_THAT(error_of([&] { add_daemon_source(R"({type = "igtl", modality = 2})", config); }),
              HasSubstr("--source: source.modality: must be a string"));
  EXPECT_THAT(error_of([&] { add_daemon_source(R"({type = "igtl", modalty = "sonar"})", config); }),
              HasSubstr("source.modalty: unknown key for a igtl source"));
  // The other sources' scans carry their own metadata (frames, files, recordings): no key.
  EXPECT_THAT(error_of([&] {
                add_daemon_source(R"({type = "tcp", listen = "127.0.0.1:0", )"
                                  R"(modality = "sonar"})",
                                  config);
              }),
              HasSubstr("source.modality: unknown key for a tcp source"));
}

TEST(DaemonConfig, ErrorsNameWhereAndWhatIsAccepted) {
  TempDir dir;
  DaemonConfig config = default_daemon_config();
  const auto typo = dir / "a.toml";
  write_file(typo, "[ingest]\nqueue_capacty = 3\n");
  EXPECT_THAT(error_of([&] { apply_daemon_config_file(typo, config); }),
              HasSubstr("a.toml:2: ingest.queue_capacty: unknown key (known: "));
  const auto port = dir / "b.toml";
  write_file(port, "[[source]]\ntype = \"tcp\"\nlisten = \"x:99999\"\n");
  EXPECT_THAT(error_of([&] { apply_daemon_config_file(port, config); }),
              HasSubstr("b.toml:3: source.listen: \"x:99999\": the port must be a number"));
  const auto key = dir / "c.toml";
  write_file(key, "[[source]]\ntype = \"watch\"\ndir = \"/x\"\n");
  EXPECT_THAT(error_of([&] { apply_daemon_config_file(key, config); }),
              HasSubstr("c.toml:3: source.dir: unknown key for a watch source (known: type, "
                        "directory, existing, filter)"));
  EXPECT_THAT(
      error_of([&] { add_daemon_source(R"({type = "usb", device = "04b4-00f1"})", config); }),
      HasSubstr("--source: source.device: "));
  EXPECT_THAT(error_of([&] {
                add_daemon_source(R"({type = "usb", device = "04b4:00f1", endpoint = 2})", config);
              }),
              HasSubstr("must be a bulk IN endpoint address"));
  const auto both = dir / "e.toml";
  write_file(both, "[[source]]\ntype = \"tcp\"\nlisten = \"a:1\"\nconnect = \"b:2\"\n");
  EXPECT_THAT(error_of([&] { apply_daemon_config_file(both, config); }),
              HasSubstr("needs either listen"));
  const auto missing = dir / "d.toml";
  write_file(missing, "[[source]]\ntype = \"replay\"\n");
  EXPECT_THAT(error_of([&] { apply_daemon_config_file(missing, config); }),
              HasSubstr("a replay source needs path = \"PATH\""));
  EXPECT_THAT(error_of([&] {
                add_daemon_source(R"({type = "synthetic", filter = {sample = 3}})", config);
              }),
              HasSubstr("--source: source.filter.sample: unknown key (known: angle_step_deg"));
  EXPECT_THAT(error_of([&] { add_daemon_source("tcp", config); }),
              HasSubstr("--source tcp: not a TOML inline table"));
  EXPECT_THAT(error_of([&] { apply_daemon_override("daemon.max_frame_rate_hz=-1", config); }),
              HasSubstr("--set: daemon.max_frame_rate_hz: must be a positive number"));
  // The fault-injection delay: off in the shipped file, bounded when set.
  EXPECT_EQ(config.render_delay_s, 0.0);
  apply_daemon_override("daemon.render_delay_s=0.25", config);
  EXPECT_EQ(config.render_delay_s, 0.25);
  EXPECT_THAT(error_of([&] { apply_daemon_override("daemon.render_delay_s=61", config); }),
              HasSubstr("--set: daemon.render_delay_s: must be at most 60 (seconds)"));
  EXPECT_THAT(
      error_of([&] { add_daemon_source(R"({type = "synthetic", kind = "radar"})", config); }),
      HasSubstr("must be \"sonar\" or \"ultrasound\""));
}

TEST(DaemonConfig, HttpServesOnLoopbackByDefaultAndItsKeysAreCheckedWithTheirLine) {
  DaemonConfig config = default_daemon_config();
  apply_daemon_config_file(ECHOSLICE_CONFIG_DIR "/echoslice.toml", config);
  EXPECT_TRUE(config.http.enabled);
  EXPECT_EQ(config.http.address, "127.0.0.1");
  EXPECT_EQ(config.http.port, 8080);
  EXPECT_EQ(config.http.max_clients, 64u);
  EXPECT_EQ(config.http.jpeg_quality, 85u);

  TempDir dir;
  const auto file = dir / "h.toml";
  write_file(file, "[http]\nlisten = \"0.0.0.0:0\"\nmax_clients = 3\njpeg_quality = 60\n");
  apply_daemon_config_file(file, config);
  EXPECT_EQ(config.http.address, "0.0.0.0");
  EXPECT_EQ(config.http.port, 0);
  EXPECT_EQ(config.http.max_clients, 3u);
  EXPECT_EQ(config.http.jpeg_quality, 60u);
  apply_daemon_override("http.listen=", config);
  EXPECT_FALSE(config.http.enabled);
  apply_daemon_override("http.listen=[::1]:9000", config);
  EXPECT_TRUE(config.http.enabled);
  EXPECT_EQ(config.http.address, "::1");
  EXPECT_EQ(config.http.port, 9000);

  const auto bad = dir / "bad.toml";
  write_file(bad, "[http]\nmax_clients = 2\nlisten = \"localhost\"\n");
  EXPECT_THAT(error_of([&] { apply_daemon_config_file(bad, config); }),
              HasSubstr("bad.toml:3: http.listen: \"localhost\" must be ADDRESS:PORT"));
  write_file(bad, "[http]\njpeg_quality = 101\n");
  EXPECT_THAT(error_of([&] { apply_daemon_config_file(bad, config); }),
              HasSubstr("bad.toml:2: http.jpeg_quality: must be an integer from 1 to 100"));
  write_file(bad, "[http]\nport = 80\n");
  EXPECT_THAT(error_of([&] { apply_daemon_config_file(bad, config); }),
              HasSubstr("bad.toml:2: http.port: unknown key (known: "));
  EXPECT_THAT(error_of([&] { apply_daemon_override("http.max_clients=0", config); }),
              HasSubstr("--set: http.max_clients: must be an integer from 1 to 4096"));
}

TEST(DaemonConfig, TheFrameStreamIsOffByDefaultAndItsKeysAreCheckedWithTheirLine) {
  DaemonConfig config = default_daemon_config();
  apply_daemon_config_file(ECHOSLICE_CONFIG_DIR "/echoslice.toml", config);
  EXPECT_FALSE(config.frame_stream.enabled);
  EXPECT_EQ(config.frame_stream.format, FramePixelFormat::Jpeg);
  EXPECT_EQ(config.frame_stream.max_clients, 16u);

  TempDir dir;
  const auto file = dir / "s.toml";
  write_file(file,
             "[output]\nframe_stream = \"127.0.0.1:9090\"\nframe_stream_format = \"rgba\"\n"
             "frame_stream_max_clients = 2\n");
  apply_daemon_config_file(file, config);
  EXPECT_TRUE(config.frame_stream.enabled);
  EXPECT_EQ(config.frame_stream.address, "127.0.0.1");
  EXPECT_EQ(config.frame_stream.port, 9090);
  EXPECT_EQ(config.frame_stream.format, FramePixelFormat::Rgba8);
  EXPECT_EQ(config.frame_stream.max_clients, 2u);
  apply_daemon_override("output.frame_stream=", config);
  EXPECT_FALSE(config.frame_stream.enabled);
  apply_daemon_override("output.frame_stream=[::1]:0", config);
  EXPECT_TRUE(config.frame_stream.enabled);
  EXPECT_EQ(config.frame_stream.address, "::1");
  EXPECT_EQ(config.frame_stream.port, 0);

  const auto bad = dir / "bad.toml";
  write_file(bad, "[output]\nframe_file = \"\"\nframe_stream = \"9090\"\n");
  EXPECT_THAT(error_of([&] { apply_daemon_config_file(bad, config); }),
              HasSubstr("bad.toml:3: output.frame_stream: \"9090\" must be ADDRESS:PORT"));
  write_file(bad, "[output]\nframe_stream_format = \"png\"\n");
  EXPECT_THAT(error_of([&] { apply_daemon_config_file(bad, config); }),
              HasSubstr("bad.toml:2: output.frame_stream_format: must be \"jpeg\" or \"rgba\""));
  EXPECT_THAT(
      error_of([&] { apply_daemon_override("output.frame_stream_max_clients=0", config); }),
      HasSubstr("--set: output.frame_stream_max_clients: must be an integer from 1 to 1024"));
}

}  // namespace
}  // namespace echoslice::daemon
