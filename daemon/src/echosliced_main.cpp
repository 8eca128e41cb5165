// echosliced: the live daemon. Sources of posed scans (network, devices, replay, watched
// directories; the built-in synthetic survey when none is configured) feed the renderer;
// frames leave through the latest-frame slot (a frame file now, the streaming endpoints
// later). SIGINT and SIGTERM stop it cleanly; SIGHUP reads the configuration again.

#include <csignal>
#include <cstdio>
#include <exception>
#include <optional>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include "echoslice/daemon/config/daemon_config.hpp"
#include "echoslice/daemon/pipeline/allocator_tuning.hpp"
#include "echoslice/daemon/pipeline/crash_report.hpp"
#include "echoslice/daemon/pipeline/live_daemon.hpp"
#include "echoslice/daemon/pipeline/servers.hpp"

namespace {

// Blocked in every thread (they inherit the mask) and taken synchronously by the main loop,
// so that no handler runs inside a library call and the shutdown runs on an ordinary thread.
sigset_t handled_signals() {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGTERM);
  sigaddset(&set, SIGHUP);
  return set;
}

// What the command line asks for, in the order it is applied; read at start and again for
// each SIGHUP, so that a reload sees the same --set and --source as the start did.
struct ConfigurationSources {
  std::string config_file;
  std::vector<std::string> overrides;
  std::vector<std::string> sources;
  std::optional<double> run_for_s;

  echoslice::daemon::DaemonConfig read() const {
    using namespace echoslice;
    daemon::DaemonConfig config = daemon::default_daemon_config();
    if (!config_file.empty()) daemon::apply_daemon_config_file(config_file, config);
    for (const std::string& assignment : overrides)
      daemon::apply_daemon_override(assignment, config);
    for (const std::string& source : sources) daemon::add_daemon_source(source, config);
    if (run_for_s) config.run_for_s = run_for_s;
    return config;
  }
};

void reload(echoslice::daemon::LiveDaemon& live, const ConfigurationSources& from) {
  if (from.config_file.empty()) {
    spdlog::info("reload: no --config file, nothing to read again");
    return;
  }
  try {
    live.reload(from.read(), from.config_file);
  } catch (const std::exception& error) {
    live.reload_failed(error.what());
  }
}

}  // namespace

int main(int argc, char** argv) {
  using namespace echoslice;
  daemon::keep_scan_buffers_mapped();
  daemon::report_fatal_signals();
  CLI::App app{
      "echosliced — the echoslice live daemon: renders a stream of posed 2D acoustic scans as "
      "an illuminated volume, without a voxel grid, and writes the newest frame.\n"
      "With no source configured it runs on a built-in synthetic sonar survey (a vessel "
      "circling over fish schools, pinging at its own rate). Sources are "
      "[[source]] tables in the configuration (config/echoslice.toml documents every key) or "
      "--source; `echoslice send RECORDING --to HOST:PORT` streams a recording into a tcp "
      "source. SIGINT or SIGTERM stop it cleanly; exit status 0 then, 1 when the renderer "
      "failed, 2 for a configuration or start-up error. SIGHUP reads --config again: its "
      "render settings replace those in force (control commands' too); a file with an error "
      "is refused with the reason and the running configuration kept; sources, [ingest], "
      "[output] and [http] change only at a restart."};
  app.set_version_flag("--version", std::string("echosliced ") + ECHOSLICE_VERSION);
  ConfigurationSources from;
  app.add_option("--config", from.config_file, "TOML configuration file (config/echoslice.toml)")
      ->check(CLI::ExistingFile);
  app.add_option("--set", from.overrides,
                 "Override one key, section.key=value (e.g. output.frame_file=live.png, "
                 "render.width=1024); repeatable, applied after --config");
  app.add_option("--source", from.sources,
                 "Add a source as a TOML inline table, e.g. '{type = \"tcp\", listen = "
                 "\"127.0.0.1:5600\"}'; repeatable");
  app.add_option("--run-for", from.run_for_s, "Stop by itself after this many seconds")
      ->check(CLI::PositiveNumber);
  CLI11_PARSE(app, argc, argv);

  daemon::DaemonConfig config;
  try {
    config = from.read();
  } catch (const std::exception& error) {
    fmt::print(stderr, "echosliced: {}\n", error.what());
    return 2;
  }

  const sigset_t signals = handled_signals();
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);
  try {
    daemon::LiveDaemon live(std::move(config));
    daemon::start_servers(live);
    int received = 0;
    const int status = live.run([&] {
      const timespec now{0, 0};
      while ((received = sigtimedwait(&signals, nullptr, &now)) == SIGHUP) {
        spdlog::info("SIGHUP: reading {} again",
                     from.config_file.empty() ? std::string("the command line") : from.config_file);
        reload(live, from);
      }
      return received > 0;
    });
    if (received > 0) spdlog::info("stopped by {}", received == SIGINT ? "SIGINT" : "SIGTERM");
    return status;
  } catch (const std::exception& error) {
    fmt::print(stderr, "echosliced: {}\n", error.what());
    return 2;
  }
}
