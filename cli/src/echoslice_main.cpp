// echoslice: the command-line toolkit. Each command registers itself (command.hpp); main
// parses the command line once and runs the command given.

#include <cstdio>
#include <exception>
#include <string>

#include <fmt/format.h>
#include <CLI/CLI.hpp>

#include "command.hpp"
#include "echoslice/daemon/pipeline/allocator_tuning.hpp"

int main(int argc, char** argv) {
  using namespace echoslice;
  daemon::keep_scan_buffers_mapped();
  CLI::App app{
      "echoslice — posed 2D acoustic scans (sonar pings, freehand ultrasound frames) to "
      "illuminated 3D volume renderings, without a voxel grid.\n"
      "Recorded surveys are directories of bitmaps with TOML headers (docs/formats.md); PLUS "
      "sequence metafiles and Kongsberg KMALL water column are read directly."};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("echoslice ") + ECHOSLICE_VERSION);

  // The order of `echoslice --help`.
  cli::Commands commands;
  cli::add_synth_command(app, commands);
  cli::add_info_command(app, commands);
  cli::add_send_command(app, commands);
  cli::add_render_command(app, commands);
  cli::add_convert_command(app, commands);
  cli::add_bench_commands(app, commands);
  cli::add_filter_command(app, commands);
  cli::add_schools_command(app, commands);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& error) {
    return app.exit(error);
  }
  try {
    for (const cli::Command& command : commands) {
      if (command.subcommand->parsed()) return command.run();
    }
  } catch (const std::exception& error) {
    fmt::print(stderr, "echoslice: {}\n", error.what());
    return 1;
  }
  return 0;
}
