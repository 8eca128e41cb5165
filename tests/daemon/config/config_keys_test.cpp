// The one list of configuration keys (config_keys.inc) against what a user reads and what the
// code spells: config/echoslice.toml documents exactly the keys of the list, and no code
// above the configuration names a key but through the list's constants.

#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "echoslice/daemon/config/config_keys.hpp"
#include "echoslice/daemon/config/daemon_config.hpp"

namespace echoslice::daemon {
namespace {

std::set<std::string> listed_keys() {
  std::set<std::string> keys;
  for (const ConfigKey& key : kRenderKeys) keys.emplace(key.name);
  for (const ConfigKey& key : kDaemonKeys) keys.emplace(key.name);
  return keys;
}

// "section.key" for every `key = …` line, commented out or not, in the [section]s before the
// sources (whose keys are a source's, not the list's; the file shows them commented out).
std::set<std::string> documented_keys(const std::filesystem::path& file) {
  std::ifstream in(file);
  EXPECT_TRUE(in) << file;
  const std::regex section(R"(^\[([a-z_]+)\])");
  const std::regex assignment(R"(^#?\s*([a-z_]+)\s*=)");
  std::set<std::string> keys;
  std::string current;
  std::string line;
  while (std::getline(in, line)) {
    std::smatch m;
    if (line.starts_with("# Sources:") || line.starts_with("[[source]]")) break;
    if (std::regex_search(line, m, section)) {
      current = m[1];
    } else if (!current.empty() && std::regex_search(line, m, assignment)) {
      keys.insert(current + "." + m[1].str());
    }
  }
  return keys;
}

TEST(ConfigKeys, TheShippedConfigurationDocumentsEveryKeyAndNoOther) {
  const std::set<std::string> documented =
      documented_keys(std::filesystem::path(ECHOSLICE_CONFIG_DIR) / "echoslice.toml");
  std::vector<std::string> undocumented;
  for (const std::string& key : listed_keys()) {
    if (!documented.contains(key)) undocumented.push_back(key);
  }
  std::vector<std::string> unknown;
  for (const std::string& key : documented) {
    if (!listed_keys().contains(key)) unknown.push_back(key);
  }
  EXPECT_THAT(undocumented, ::testing::IsEmpty()) << "keys config/echoslice.toml does not show";
  EXPECT_THAT(unknown, ::testing::IsEmpty()) << "keys config/echoslice.toml shows that are none";
  EXPECT_GT(documented.size(), 50u);  // the parse above found the file's keys at all
}

TEST(ConfigKeys, EveryKeyIsAcceptedByOverrideWithItsDefault) {
  // Each listed key reaches a setter: an unknown one would be refused as unknown.
  for (const ConfigKey& key : kRenderKeys) {
    DaemonConfig config = default_daemon_config();
    try {
      apply_daemon_override(std::string(key.name) + "=\"\"", config);
    } catch (const std::exception& error) {
      EXPECT_THAT(error.what(), ::testing::Not(::testing::HasSubstr("unknown key"))) << key.name;
    }
  }
  for (const ConfigKey& key : kDaemonKeys) {
    DaemonConfig config = default_daemon_config();
    try {
      apply_daemon_override(std::string(key.name) + "=\"\"", config);
    } catch (const std::exception& error) {
      EXPECT_THAT(error.what(), ::testing::Not(::testing::HasSubstr("unknown key"))) << key.name;
    }
  }
}

// The modules that can see the list (the daemon, the command-line tool, the viewer) spell no
// key as a string literal of its own: a renamed key then cannot leave a stale name behind.
// io, reconstruction, render and filter lie below the configuration and cannot include the
// list; they name keys only in their messages. Tests, docs and config/ write keys as a user
// does.
TEST(ConfigKeys, NoKeyNameIsAStringLiteralOutsideTheList) {
  const std::filesystem::path root(ECHOSLICE_SOURCE_DIR);
  std::vector<std::string> found;
  std::size_t files = 0;
  for (const char* module : {"daemon", "cli", "viewer"}) {
    for (const auto& entry : std::filesystem::recursive_directory_iterator(root / module)) {
      const std::filesystem::path& path = entry.path();
      if (path.extension() != ".cpp" && path.extension() != ".hpp") continue;
      if (path.stem() == "config_keys") continue;  // the list itself
      ++files;
      std::ifstream in(path);
      std::string line;
      for (int number = 1; std::getline(in, line); ++number) {
        for (const std::string& key : listed_keys()) {
          if (line.find('"' + key + '"') != std::string::npos) {
            found.push_back(fmt::format(
                "{}:{}: \"{}\"", std::filesystem::relative(path, root).string(), number, key));
          }
        }
      }
    }
  }
  EXPECT_GT(files, 50u);  // the walk found the sources at all
  EXPECT_THAT(found, ::testing::IsEmpty()) << "use daemon::keys:: (config_keys.hpp) instead";
}

}  // namespace
}  // namespace echoslice::daemon
