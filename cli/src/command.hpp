#pragma once
// The commands of `echoslice`. Each adds its CLI11 subcommand and options with
// add_<name>_command(app, commands) and leaves a Command behind: main parses the command line
// once and runs the Command whose subcommand was given.

#include <functional>
#include <vector>

namespace CLI {
class App;
}

namespace echoslice::cli {

struct Command {
  const CLI::App* subcommand;
  std::function<int()> run;  // the exit status; exceptions are reported by main
};
using Commands = std::vector<Command>;

void add_synth_command(CLI::App& app, Commands& commands);
void add_info_command(CLI::App& app, Commands& commands);
void add_send_command(CLI::App& app, Commands& commands);
void add_render_command(CLI::App& app, Commands& commands);
void add_convert_command(CLI::App& app, Commands& commands);
void add_filter_command(CLI::App& app, Commands& commands);
void add_schools_command(CLI::App& app, Commands& commands);
// `bench` and its benchmarks: render, ingest, stream, filter.
void add_bench_commands(CLI::App& app, Commands& commands);

}  // namespace echoslice::cli
