// Which parts of a reloaded configuration need a restart (config_changes.hpp): a daemon section
// is named when, and only when, one of its keys changed; the render keys that need a new
// store or new checks by key; the others never.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "echoslice/daemon/config/config_changes.hpp"

namespace echoslice::daemon {
namespace {

using ::testing::ElementsAre;
using ::testing::IsEmpty;

TEST(ConfigChanges, RenderKeysReloadAndEachRestartOnlySectionIsNamedWhenItChanged) {
  DaemonConfig running = default_daemon_config();
  add_daemon_source(R"({type = "tcp", listen = "127.0.0.1:5600"})", running);

  DaemonConfig next = running;
  apply_daemon_override("light.tilt=70", next);
  apply_daemon_override("render.width=320", next);
  apply_daemon_override("store.capacity=64", next);
  EXPECT_THAT(restart_only_changes(running, next), IsEmpty());

  const auto changed_by = [&](const char* assignment) {
    DaemonConfig changed = running;
    apply_daemon_override(assignment, changed);
    return restart_only_changes(running, changed);
  };
  EXPECT_THAT(changed_by("ingest.queue_capacity=8"), ElementsAre("[ingest]"));
  EXPECT_THAT(changed_by("daemon.max_frame_rate_hz=2"), ElementsAre("[daemon]"));
  EXPECT_THAT(changed_by("output.frame_file=other.png"), ElementsAre("[output]"));
  EXPECT_THAT(changed_by("http.listen=127.0.0.1:8081"), ElementsAre("[http]"));
  EXPECT_THAT(changed_by("ingest.default_source=ultrasound"), ElementsAre("[ingest]"));
  EXPECT_THAT(changed_by("output.frame_stream=127.0.0.1:9091"), ElementsAre("[output]"));
  // The render keys a reload cannot take are named one by one.
  EXPECT_THAT(changed_by("store.time_to_live_s=30"), ElementsAre("store.time_to_live_s"));
  EXPECT_THAT(changed_by("render.tiles=4"), ElementsAre("render.tiles"));
  EXPECT_THAT(changed_by("render.near_field=off"), ElementsAre("render.near_field"));
  EXPECT_THAT(changed_by("scan.max_width=640"), ElementsAre("scan.max_width"));
  // run_for_s bounds one run: a reload neither takes nor names it.
  EXPECT_THAT(changed_by("daemon.run_for_s=5"), IsEmpty());

  // A source's address, or its filter, is a change; the same source again is not.
  DaemonConfig moved = default_daemon_config();
  add_daemon_source(R"({type = "tcp", listen = "127.0.0.1:5601"})", moved);
  EXPECT_THAT(restart_only_changes(running, moved), ElementsAre("[[source]]"));
  DaemonConfig filtered = default_daemon_config();
  add_daemon_source(R"({type = "tcp", listen = "127.0.0.1:5600", filter = true})", filtered);
  EXPECT_THAT(restart_only_changes(running, filtered), ElementsAre("[[source]]"));
  DaemonConfig same = default_daemon_config();
  add_daemon_source(R"({listen = "127.0.0.1:5600", type = "tcp"})", same);  // keys reordered
  EXPECT_THAT(restart_only_changes(running, same), IsEmpty());
}

// Every key of a source counts, not a chosen few: each of these was a source's key that a
// reload once took silently although only a restart applies it.
TEST(ConfigChanges, AnyKeyOfASourceIsAChange) {
  const auto differ = [](const char* before, const char* after) {
    DaemonConfig running = default_daemon_config();
    add_daemon_source(before, running);
    DaemonConfig next = default_daemon_config();
    add_daemon_source(after, next);
    return restart_only_changes(running, next);
  };
  EXPECT_THAT(differ(R"({type = "synthetic", seed = 1})", R"({type = "synthetic", seed = 2})"),
              ElementsAre("[[source]]"));
  EXPECT_THAT(differ(R"({type = "tcp", connect = "127.0.0.1:5600"})",
                     R"({type = "tcp", connect = "127.0.0.1:5600", reconnect_s = 5})"),
              ElementsAre("[[source]]"));
  EXPECT_THAT(differ(R"({type = "udp", listen = "127.0.0.1:5600"})",
                     R"({type = "udp", listen = "127.0.0.1:5600", receive_buffer_bytes = 65536})"),
              ElementsAre("[[source]]"));
  EXPECT_THAT(differ(R"({type = "tcp", listen = "127.0.0.1:5600", filter = true})",
                     R"({type = "tcp", listen = "127.0.0.1:5600", filter = {samples = 7}})"),
              ElementsAre("[[source]]"));
  EXPECT_THAT(differ(R"({type = "synthetic", seed = 1})", R"({type = "synthetic", seed = 1})"),
              IsEmpty());
}

}  // namespace
}  // namespace echoslice::daemon
