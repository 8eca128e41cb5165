// echoslice: the command-line toolkit (synthesize surveys, inspect them; rendering and
// streaming commands arrive with their modules).

#include <algorithm>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <CLI/CLI.hpp>

#include "echoslice/daemon/allocator_tuning.hpp"
#include "echoslice/daemon/bench_command.hpp"
#include "echoslice/daemon/bench_filter_command.hpp"
#include "echoslice/daemon/bench_stream_command.hpp"
#include "echoslice/daemon/convert_command.hpp"
#include "echoslice/daemon/filter_command.hpp"
#include "echoslice/daemon/info_command.hpp"
#include "echoslice/daemon/render_command.hpp"
#include "echoslice/daemon/render_config.hpp"
#include "echoslice/daemon/send_command.hpp"
#include "echoslice/daemon/synth_command.hpp"

namespace {

using namespace echoslice;

template <class T>
std::map<std::string, T> choices(std::initializer_list<std::pair<const std::string, T>> list) {
  return std::map<std::string, T>(list);
}

// Options shared by the commands that open recordings.
struct RecordingFlags {
  std::string calibration;
  std::string db_range;
  std::string sonar_pixels = "u8";
};

void add_recording_flags(CLI::App* command, RecordingFlags& flags) {
  command
      ->add_option("--calibration", flags.calibration,
                   "PLUS device-set XML with the probe calibration (ImageToProbe, clip "
                   "rectangle, fan) for a .mha/.mhd/.nrrd sequence")
      ->check(CLI::ExistingFile);
  command->add_option("--db-range", flags.db_range,
                      "Sonar amplitudes MIN,MAX in dB mapped to intensities 0..1 (default "
                      "-40,20)");
  command->add_option("--sonar-pixels", flags.sonar_pixels, "Sonar scan pixels: u8 | f32")
      ->check(CLI::IsMember({"u8", "f32"}))
      ->capture_default_str();
}

// False (with the reason on stderr) when a flag's value is unusable.
bool apply_recording_flags(const RecordingFlags& flags, io::RecordingOptions& options,
                           const char* command) {
  if (!flags.calibration.empty()) options.calibration = flags.calibration;
  if (!flags.db_range.empty()) {
    auto range = io::parse_db_range(flags.db_range);
    if (!range) {
      fmt::print(stderr, "echoslice {}: --db-range: {}\n", command, range.error().message);
      return false;
    }
    options.db_range = range.value();
  }
  options.sonar_pixel_format = *io::parse_pixel_format(flags.sonar_pixels);
  return true;
}

bool is_plus_sequence(const std::filesystem::path& input) {
  const std::string ext = input.extension().string();
  return ext == ".mha" || ext == ".mhd" || ext == ".nrrd";
}

constexpr const char* kInputHelp =
    "Survey directory, PLUS sequence (.mha, .mhd, .nrrd) or Kongsberg .kmall (with its "
    ".kmwcd beside it)";

}  // namespace

int main(int argc, char** argv) {
  daemon::keep_scan_buffers_mapped();
  CLI::App app{
      "echoslice — posed 2D acoustic scans (sonar pings, freehand ultrasound frames) to "
      "illuminated 3D volume renderings, without a voxel grid.\n"
      "Recorded surveys are directories of bitmaps with TOML headers (docs/formats.md); PLUS "
      "sequence metafiles and Kongsberg KMALL water column are read directly."};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("echoslice ") + ECHOSLICE_VERSION);

  daemon::SynthCommandOptions synth;
  std::string synth_kind = "sonar";
  std::string synth_track = "straight";
  std::string synth_pixel_format = "u8";
  std::string synth_bitmap;
  auto* synth_cmd = app.add_subcommand(
      "synth",
      "Write a synthetic survey: a vessel's ME70-like sonar fans over fish schools and a sea "
      "bottom, or a freehand ultrasound sweep over a phantom. Deterministic for a seed; also "
      "writes ground_truth.toml, the analytic scene.");
  synth_cmd->add_option("OUT", synth.output, "Survey directory to create (must be empty)")
      ->required();
  synth_cmd->add_option("--kind", synth_kind, "sonar | ultrasound")
      ->check(CLI::IsMember({"sonar", "ultrasound"}))
      ->capture_default_str();
  synth_cmd->add_option("--pings", synth.synthetic.pings, "Number of scans (pings or frames)")
      ->check(CLI::Range(1u, 1000000u))
      ->capture_default_str();
  synth_cmd
      ->add_option("--track", synth_track,
                   "straight | turn (90° sonar, 60° ultrasound) | zigzag | loop (360°, "
                   "successive scans intersect)")
      ->check(CLI::IsMember({"straight", "turn", "zigzag", "loop"}))
      ->capture_default_str();
  synth_cmd->add_option("--seed", synth.synthetic.seed, "Random seed: same seed, same bytes")
      ->capture_default_str();
  synth_cmd
      ->add_option("--width", synth.synthetic.width,
                   "Image width: beams (sonar, default 45) or pixels (ultrasound, 128)")
      ->check(CLI::Range(1u, 8192u));
  synth_cmd
      ->add_option("--height", synth.synthetic.height,
                   "Image height: range samples (sonar, default 256) or pixels "
                   "(ultrasound, 160)")
      ->check(CLI::Range(1u, 8192u));
  synth_cmd->add_option("--pixel-format", synth_pixel_format, "u8 | u16 | f32")
      ->check(CLI::IsMember({"u8", "u16", "f32"}))
      ->capture_default_str();
  synth_cmd
      ->add_option("--bitmap", synth_bitmap,
                   "png | tif | exr (default: png for u8/u16, exr for f32)")
      ->check(CLI::IsMember({"png", "tif", "exr"}));
  synth_cmd->add_flag("--force", synth.overwrite,
                      "Replace survey.toml, scans/ and ground_truth.toml in a non-empty OUT");
  synth_cmd->add_flag("--stabilised", synth.synthetic.stabilised,
                      "Sonar: beams stabilised against roll and pitch (the ME70's are)");
  bool no_ground_truth = false;
  synth_cmd->add_flag("--no-ground-truth", no_ground_truth, "Do not write ground_truth.toml");

  daemon::InfoCommandOptions info;
  auto* info_cmd = app.add_subcommand(
      "info",
      "Summarise a recorded survey: scan count, time span, mean rate, image sizes, geometry, "
      "world bounding box, and every problem found (file, line, field). Exit status 0: all "
      "scans valid; 1: some scans skipped; 2: input unusable.");
  info_cmd->add_option("INPUT", info.input, kInputHelp)->required();
  RecordingFlags info_recording;
  add_recording_flags(info_cmd, info_recording);
  info_cmd->add_flag("--json", info.json, "Print the report as JSON");
  info_cmd->add_option("--max-width", info.limits.max_width, "Largest accepted image width")
      ->capture_default_str();
  info_cmd->add_option("--max-height", info.limits.max_height, "Largest accepted image height")
      ->capture_default_str();
  info_cmd
      ->add_option("--orthonormal-tolerance", info.limits.orthonormal_tolerance,
                   "Largest accepted |RᵀR − I| element of a pose's rotation part")
      ->capture_default_str();

  daemon::SendCommandOptions send;
  std::string send_to;
  auto* send_cmd = app.add_subcommand(
      "send",
      "Stream a recording into a running daemon over TCP or UDP (docs/protocol.md), at the "
      "recorded pace times --speed.");
  send_cmd->add_option("INPUT", send.input, kInputHelp)->required();
  RecordingFlags send_recording;
  add_recording_flags(send_cmd, send_recording);
  send_cmd
      ->add_option("--to", send_to,
                   "The daemon's source: HOST:PORT or tcp://HOST:PORT (TCP), udp://HOST:PORT")
      ->required();
  auto* send_datagram_bytes =
      send_cmd
          ->add_option("--datagram-bytes", send.datagram_bytes,
                       "UDP: largest datagram, fragment header included (1400 on a LAN avoids "
                       "IP fragmentation)")
          ->check(CLI::Range(io::kFragmentHeaderBytes + 1, io::kMaxDatagramBytes))
          ->capture_default_str();
  send_cmd
      ->add_option("--speed", send.speed,
                   "Pace: recorded timing × this (2 = twice as fast); 0: as fast as possible")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  send_cmd->add_flag("--loop", send.loop, "Start again after the last scan (stop with Ctrl-C)");

  daemon::RenderCommandOptions render_options;  // defaults, then --config, --set, flags
  daemon::RenderCommandOptions render_cli;      // what the flags say
  std::string render_config;
  std::vector<std::string> render_sets;
  std::vector<double> eye, target, up;
  std::optional<double> fov_deg, ortho_m;
  std::string compositing = "alpha";
  std::string transfer_file;
  std::vector<double> background;
  auto* render_cmd = app.add_subcommand(
      "render",
      "Render a survey as an illuminated volume straight from its scans (no voxel grid), as "
      "it looks after its last scan, or one frame per arriving scan (--frames).");
  render_cmd->add_option("INPUT", render_cli.input, kInputHelp)->required();
  RecordingFlags render_recording;
  add_recording_flags(render_cmd, render_recording);
  render_cmd
      ->add_option("-o,--output", render_cli.output,
                   "Image file (.png, .tif, .exr, .jpg); a directory with --frames")
      ->required();
  render_cmd
      ->add_option("--frames", render_cli.frames_every,
                   "Write a frame after every N-th scan into the output directory")
      ->check(CLI::PositiveNumber);
  render_cmd->add_option("--width", render_cli.settings.width, "Image width in pixels")
      ->check(CLI::Range(1u, 16384u))
      ->capture_default_str();
  render_cmd->add_option("--height", render_cli.settings.height, "Image height in pixels")
      ->check(CLI::Range(1u, 16384u))
      ->capture_default_str();
  render_cmd->add_option("--eye", eye, "Camera position x,y,z in world metres")
      ->expected(3)
      ->delimiter(',');
  render_cmd->add_option("--target", target, "Point looked at, x,y,z")->expected(3)->delimiter(',');
  render_cmd->add_option("--up", up, "Up direction x,y,z (default 0,0,1)")
      ->expected(3)
      ->delimiter(',');
  auto* fov = render_cmd->add_option("--fov", fov_deg,
                                     "Vertical field of view in degrees "
                                     "(perspective, default 35)");
  render_cmd->add_option("--ortho", ortho_m, "Orthographic view of this height in metres")
      ->excludes(fov);
  render_cmd
      ->add_option("--planes", render_cli.settings.planes,
                   "Number of view-aligned planes across the volume's depth")
      ->check(CLI::PositiveNumber);
  render_cmd
      ->add_option("--spacing", render_cli.settings.sample_spacing_m,
                   "Distance between planes in metres (default: the data's resolution)")
      ->check(CLI::PositiveNumber);
  render_cmd
      ->add_option("--skip-tolerance", render_cli.settings.skip_tolerance_m,
                   "Error-bounded skipping: pairs span as many scans (up to --skip, default 32) "
                   "as keep each skipped scan within this many metres of its interpolation")
      ->check(CLI::PositiveNumber);
  render_cmd->add_option("--skip", render_cli.settings.skip, "Scan skipping k")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  render_cmd
      ->add_option("--compositing", compositing,
                   "alpha (newer over older) | overwrite (newest wins) where polygons of "
                   "one plane overlap")
      ->check(CLI::IsMember({"alpha", "overwrite"}))
      ->capture_default_str();
  render_cmd->add_option("--transfer", transfer_file,
                         "Transfer function file (config/transfer/*.toml; docs/rendering.md)");
  render_cmd->add_option("--background", background, "Background colour r,g,b in [0, 1]")
      ->expected(3)
      ->delimiter(',');
  render_cmd
      ->add_option("--capacity", render_cli.capacity,
                   "Scans the store holds (default: all of the survey)")
      ->check(CLI::PositiveNumber);
  render_cmd
      ->add_option("--tiles", render_cli.tile_grid,
                   "Cut each scan into N × N tiles; tiles the transfer function makes "
                   "transparent are not drawn")
      ->check(CLI::Range(1u, 64u))
      ->capture_default_str();
  render_cmd
      ->add_option("--config", render_config,
                   "Configuration file (config/echoslice.toml documents the keys)")
      ->check(CLI::ExistingFile);
  render_cmd->add_option("--set", render_sets,
                         "Override one configuration key: section.key=value (repeatable); "
                         "flags given on the command line win over both");
  render_cmd
      ->add_option("--ttl", render_cli.time_to_live_s,
                   "Time-to-live in seconds behind the newest scan")
      ->check(CLI::PositiveNumber);

  daemon::ConvertCommandOptions convert;
  RecordingFlags convert_recording;
  std::string convert_bitmap;
  auto* convert_cmd = app.add_subcommand(
      "convert",
      "Write a recording (PLUS sequence, Kongsberg KMALL water column, or a survey) as a "
      "survey directory: survey.toml and one bitmap with a TOML header per scan. Exit status "
      "0: every scan written; 1: some skipped or writing failed; 2: input unusable.");
  convert_cmd->add_option("INPUT", convert.input, kInputHelp)->required();
  convert_cmd->add_option("-o,--output", convert.output, "Survey directory to create")->required();
  add_recording_flags(convert_cmd, convert_recording);
  convert_cmd
      ->add_option("--bitmap", convert_bitmap,
                   "png | tif | exr (default: png for u8/u16, exr for f32)")
      ->check(CLI::IsMember({"png", "tif", "exr"}));
  convert_cmd->add_flag("--force", convert.overwrite,
                        "Replace survey.toml and scans/ in a non-empty output directory");

  daemon::BenchRenderOptions bench_options;
  std::string bench_json;
  auto* bench_cmd =
      app.add_subcommand("bench", "Benchmarks (ratios measured side by side in one run)");
  bench_cmd->require_subcommand(1);
  auto* bench_render_cmd = bench_cmd->add_subcommand(
      "render",
      "The reference workload of Paper D, Table 1: 128 scans of 434×343, 518 and 259 planes, "
      "768×407, skipping 1 and 6; median frame time beside its floor (the same planes as "
      "one-tap textured quads over the same screen area)");
  bench_render_cmd->add_option("--repeats", bench_options.repeats, "Frames per case (median)")
      ->check(CLI::Range(1u, 1000u))
      ->capture_default_str();
  bench_render_cmd->add_option("--scans", bench_options.scans, "Scans in the store")
      ->check(CLI::Range(2u, 4096u))
      ->capture_default_str();
  bench_render_cmd->add_option("--json", bench_json, "Write the JSON report to this file");
  bench_render_cmd->add_flag("--stabilised", bench_options.stabilised,
                             "Synthesise the scans with roll- and pitch-stabilised beams");
  bench_render_cmd->add_option("--skip-tolerance", bench_options.skip_tolerance_m,
                               "Add rows with error-bounded skipping at this tolerance (m)");
  bench_render_cmd->add_flag("--shadow-error", bench_options.shadow_error,
                             "Also measure the reduced occlusion buffer's error against the "
                             "full-resolution buffer updated at every plane (slow: ~1 min)");
  bench_render_cmd->add_option("--tiles", bench_options.tile_grid, "Tiles per scan side")
      ->check(CLI::Range(1u, 64u))
      ->capture_default_str();
  daemon::BenchIngestOptions bench_ingest;
  auto* bench_ingest_cmd = bench_cmd->add_subcommand(
      "ingest",
      "Scans/s accepted over loopback TCP (434×343 u8) by echosliced's pipeline in process "
      "while its render thread stores and renders them; the loss must be zero");
  bench_ingest_cmd->add_option("--scans", bench_ingest.scans, "Scans to send")
      ->check(CLI::Range(1u, 1000000u))
      ->capture_default_str();
  bench_ingest_cmd
      ->add_option("--queue", bench_ingest.queue, "Scans the queue holds (ingest.queue_capacity)")
      ->check(CLI::Range(1u, 65536u))
      ->capture_default_str();
  bench_ingest_cmd
      ->add_option("--frame-rate", bench_ingest.max_frame_rate_hz,
                   "Frames a second at most (daemon.max_frame_rate_hz)")
      ->check(CLI::Range(0.1, 1000.0))
      ->capture_default_str();

  daemon::BenchStreamOptions bench_stream;
  std::string bench_stream_json;
  auto* bench_stream_cmd = bench_cmd->add_subcommand(
      "stream",
      "Frames out: JPEG and PNG encode time, frames/s delivered to 1 and to 16 clients over "
      "loopback (MJPEG, the raw frame stream in JPEG and RGBA8), and scan-to-frame latency "
      "p50/p99 through an in-process echosliced against p99 <= one frame period + one encode");
  bench_stream_cmd->add_option("--width", bench_stream.width, "Frame width")
      ->check(CLI::Range(16u, 8192u))
      ->capture_default_str();
  bench_stream_cmd->add_option("--height", bench_stream.height, "Frame height")
      ->check(CLI::Range(16u, 8192u))
      ->capture_default_str();
  bench_stream_cmd
      ->add_option("--planes", bench_stream.planes, "Planes of the latency phase's frames")
      ->check(CLI::Range(1u, 8192u))
      ->capture_default_str();
  bench_stream_cmd
      ->add_option("--clients", bench_stream.many_clients, "Clients of the many-client cases")
      ->check(CLI::Range(1u, 1000u))
      ->capture_default_str();
  bench_stream_cmd->add_option("--delivery-s", bench_stream.delivery_s, "Seconds per delivery case")
      ->check(CLI::Range(0.5, 600.0))
      ->capture_default_str();
  bench_stream_cmd
      ->add_option("--offered-hz", bench_stream.offered_hz,
                   "Frames published per second in the delivery cases")
      ->check(CLI::Range(1.0, 100000.0))
      ->capture_default_str();
  bench_stream_cmd
      ->add_option("--latency-s", bench_stream.latency_s, "Seconds of scans in the latency phase")
      ->check(CLI::Range(1.0, 3600.0))
      ->capture_default_str();
  bench_stream_cmd
      ->add_option("--scan-rate", bench_stream.scan_rate_hz,
                   "Scans per second in the latency phase")
      ->check(CLI::Range(0.1, 1000.0))
      ->capture_default_str();
  bench_stream_cmd
      ->add_option("--frame-rate", bench_stream.max_frame_rate_hz,
                   "daemon.max_frame_rate_hz in the latency phase")
      ->check(CLI::Range(0.1, 1000.0))
      ->capture_default_str();
  bench_stream_cmd->add_option("--json", bench_stream_json, "Write the JSON report to this file");

  // Parameters shared by `filter` and `bench filter` (docs/filtering.md).
  const auto add_filter_params = [](CLI::App* command, filter::StreamlineFilterParams& params) {
    command->add_option("--step-deg", params.angle_step_deg, "Angular step δ between directions")
        ->check(CLI::Range(0.1, 90.0))
        ->capture_default_str();
    command->add_option("--samples", params.samples, "n: samples each way per direction")
        ->check(CLI::Range(1u, 64u))
        ->capture_default_str();
    command->add_option("--length", params.length, "m: RK4 steps each way along the streamline")
        ->check(CLI::Range(0u, 64u))
        ->capture_default_str();
    command->add_option("--rk4-step", params.step_px, "Sample and RK4 step in pixels")
        ->check(CLI::Range(0.05, 8.0))
        ->capture_default_str();
    command->add_option("--threads", params.threads, "Worker threads (0: all cores)")
        ->check(CLI::Range(0u, 256u))
        ->capture_default_str();
  };

  daemon::FilterCommandOptions filter_options;
  RecordingFlags filter_recording;
  std::string filter_bitmap;
  auto* filter_cmd = app.add_subcommand(
      "filter",
      "Reduce speckle with lowest-variance streamline filtering (Paper E): per pixel the "
      "direction of lowest sample variance, then the mean along its RK4 streamline; writes a "
      "survey directory. Fans are filtered in beam × range index space (docs/filtering.md). "
      "Exit status 0: every scan written; 1: some skipped or writing failed; 2: input "
      "unusable.");
  filter_cmd->add_option("INPUT", filter_options.input, kInputHelp)->required();
  filter_cmd->add_option("-o,--output", filter_options.output, "Survey directory to create")
      ->required();
  add_recording_flags(filter_cmd, filter_recording);
  add_filter_params(filter_cmd, filter_options.params);
  filter_cmd
      ->add_option("--bitmap", filter_bitmap,
                   "png | tif | exr (default: png for u8/u16, exr for f32)")
      ->check(CLI::IsMember({"png", "tif", "exr"}));
  filter_cmd->add_flag("--force", filter_options.overwrite,
                       "Replace survey.toml and scans/ in a non-empty output directory");
  filter_cmd->add_flag("--volume", filter_options.volume,
                       "The 3D variant: the scans are a stack of parallel, equally spaced "
                       "Cartesian scans (a sweep exported as a volume), filtered as one volume "
                       "with directions from rotations in the XY and XZ planes");
  filter_cmd->add_flag("--physical-spacing", filter_options.physical_spacing,
                       "With --volume: steps and directions in metres (anisotropic voxels), "
                       "not in voxels");

  daemon::BenchFilterOptions bench_filter_options;
  std::string bench_filter_json;
  auto* bench_filter_cmd = bench_cmd->add_subcommand(
      "filter",
      "Lowest-variance streamline filtering of 434×343 synthetic ultrasound scans: scans/s of "
      "the fast and the plain per-pixel implementation side by side, the speed-up, and edge "
      "displacement and noise reduction beside 3×3 median, 3×3 mean and bilateral filters");
  bench_filter_cmd->add_option("--scans", bench_filter_options.scans, "Scans for the fast timing")
      ->check(CLI::Range(1u, 65536u))
      ->capture_default_str();
  bench_filter_cmd
      ->add_option("--plain-scans", bench_filter_options.plain_scans, "Scans for the plain timing")
      ->check(CLI::Range(1u, 1000u))
      ->capture_default_str();
  add_filter_params(bench_filter_cmd, bench_filter_options.params);
  bench_filter_cmd->add_option("--json", bench_filter_json, "Write the JSON report to this file");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& error) {
    return app.exit(error);
  }

  try {
    if (*filter_cmd) {
      if (!apply_recording_flags(filter_recording, filter_options.recording, "filter")) return 2;
      if (!filter_bitmap.empty()) {
        filter_options.bitmap_format = choices<io::BitmapFormat>({{"png", io::BitmapFormat::Png},
                                                                  {"tif", io::BitmapFormat::Tiff},
                                                                  {"exr", io::BitmapFormat::Exr}})
                                           .at(filter_bitmap);
      }
      return daemon::run_filter_command(filter_options);
    }
    if (*bench_filter_cmd) {
      if (!bench_filter_json.empty()) bench_filter_options.json = bench_filter_json;
      return daemon::run_bench_filter(bench_filter_options);
    }
    if (*synth_cmd) {
      synth.synthetic.kind = *io::parse_synthetic_kind(synth_kind);
      synth.synthetic.track = *io::parse_synthetic_track(synth_track);
      synth.synthetic.pixel_format = *io::parse_pixel_format(synth_pixel_format);
      if (!synth_bitmap.empty()) {
        synth.bitmap_format = choices<io::BitmapFormat>({{"png", io::BitmapFormat::Png},
                                                         {"tif", io::BitmapFormat::Tiff},
                                                         {"exr", io::BitmapFormat::Exr}})
                                  .at(synth_bitmap);
      }
      synth.ground_truth = !no_ground_truth;
      return daemon::run_synth_command(synth);
    }
    if (*info_cmd) {
      if (!apply_recording_flags(info_recording, info.recording, "info")) return 2;
      return daemon::run_info_command(info);
    }
    if (*send_cmd) {
      if (!apply_recording_flags(send_recording, send.recording, "send")) return 2;
      if (io::Status to = daemon::parse_send_destination(send_to, send); !to) {
        fmt::print(stderr, "echoslice send: {}\n", to.error().message);
        return 2;
      }
      if (send_datagram_bytes->count() > 0 && send.transport != daemon::SendTransport::Udp) {
        fmt::print(stderr, "echoslice send: --datagram-bytes applies to udp:// only (--to {})\n",
                   send_to);
        return 2;
      }
      return daemon::run_send_command(send);
    }
    if (*convert_cmd) {
      if (!apply_recording_flags(convert_recording, convert.recording, "convert")) return 2;
      if (!convert_bitmap.empty()) {
        convert.bitmap_format = choices<io::BitmapFormat>({{"png", io::BitmapFormat::Png},
                                                           {"tif", io::BitmapFormat::Tiff},
                                                           {"exr", io::BitmapFormat::Exr}})
                                    .at(convert_bitmap);
      }
      return daemon::run_convert_command(convert);
    }
    if (*bench_ingest_cmd) return daemon::run_bench_ingest(bench_ingest);
    if (*bench_stream_cmd) {
      if (!bench_stream_json.empty()) bench_stream.json = bench_stream_json;
      return daemon::run_bench_stream(bench_stream);
    }
    if (*bench_render_cmd) {
      if (!bench_json.empty()) bench_options.json = bench_json;
      return daemon::run_bench_render(bench_options);
    }
    if (*render_cmd) {
      render_options.input = render_cli.input;
      render_options.output = render_cli.output;
      render_options.frames_every = render_cli.frames_every;
      if (!apply_recording_flags(render_recording, render_options.recording, "render")) return 2;
      if (!render_config.empty()) daemon::apply_render_config_file(render_config, render_options);
      for (const std::string& assignment : render_sets) {
        daemon::apply_render_override(assignment, render_options);
      }
      // Flags given explicitly win over the configuration.
      auto given = [&](const char* name) { return render_cmd->count(name) > 0; };
      render::RenderSettings& settings = render_options.settings;
      if (given("--width")) settings.width = render_cli.settings.width;
      if (given("--height")) settings.height = render_cli.settings.height;
      if (given("--planes")) settings.planes = render_cli.settings.planes;
      if (given("--spacing")) settings.sample_spacing_m = render_cli.settings.sample_spacing_m;
      if (given("--skip")) settings.skip = render_cli.settings.skip;
      if (given("--skip-tolerance"))
        settings.skip_tolerance_m = render_cli.settings.skip_tolerance_m;
      if (given("--tiles")) render_options.tile_grid = render_cli.tile_grid;
      if (given("--capacity")) render_options.capacity = render_cli.capacity;
      if (given("--ttl")) render_options.time_to_live_s = render_cli.time_to_live_s;
      if (!eye.empty() || !target.empty()) {
        if (eye.empty() || target.empty()) {
          fmt::print(stderr, "echoslice render: --eye and --target go together\n");
          return 1;
        }
        render::Camera camera;
        camera.eye = {eye[0], eye[1], eye[2]};
        camera.target = {target[0], target[1], target[2]};
        if (!up.empty()) camera.up = {up[0], up[1], up[2]};
        if (fov_deg) camera.vertical_fov_deg = *fov_deg;
        camera.ortho_height_m = ortho_m;
        settings.camera = camera;
      } else if (fov_deg || ortho_m || !up.empty()) {
        if (!settings.camera) {
          fmt::print(stderr,
                     "echoslice render: --fov, --ortho and --up need --eye and --target (or "
                     "camera.eye and camera.target in the configuration)\n");
          return 1;
        }
        if (!up.empty()) settings.camera->up = {up[0], up[1], up[2]};
        if (fov_deg) settings.camera->vertical_fov_deg = *fov_deg;
        if (ortho_m) settings.camera->ortho_height_m = ortho_m;
      }
      if (given("--compositing")) {
        settings.compositing = compositing == "overwrite" ? render::Compositing::Overwrite
                                                          : render::Compositing::AlphaBlend;
      }
      if (!background.empty()) settings.background = {background[0], background[1], background[2]};
      if (!transfer_file.empty()) {
        auto transfer = render::TransferFunction::from_file(transfer_file);
        if (!transfer) {
          fmt::print(stderr, "echoslice render: {}\n", transfer.error().message);
          return 1;
        }
        settings.transfer = transfer.value();
      }
      const bool transfer_configured =
          !transfer_file.empty() || !render_config.empty() ||
          std::any_of(render_sets.begin(), render_sets.end(), [](const std::string& set) {
            return set.rfind("render.transfer_function", 0) == 0;
          });
      // The built-in default is on the sonar's scale; a PLUS sequence (ultrasound) rendered
      // without a transfer function of its own gets the ultrasound preset.
      if (!transfer_configured && is_plus_sequence(render_options.input)) {
        settings.transfer = render::ultrasound_transfer_function();
      }
      return daemon::run_render_command(render_options);
    }
  } catch (const std::exception& error) {
    fmt::print(stderr, "echoslice: {}\n", error.what());
    return 1;
  }
  return 0;
}
