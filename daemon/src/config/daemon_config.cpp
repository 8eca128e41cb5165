#include "echoslice/daemon/config/daemon_config.hpp"

#include <algorithm>
#include <map>
#include <sstream>
#include <vector>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <toml++/toml.h>

#include "config/key_access.hpp"

namespace echoslice::daemon {

namespace {

using namespace config;

// In alphabetical order, the easier to scan for a near miss.
std::string daemon_keys() {
  std::vector<std::string_view> names;
  for (const ConfigKey& key : kDaemonKeys) names.push_back(key.name);
  std::sort(names.begin(), names.end());
  return fmt::format("{}", fmt::join(names, ", "));
}

void apply(const std::string& key, const ConfigValue& value, const Where& where,
           DaemonConfig& config, const std::filesystem::path& base) {
  const auto index = daemon_key_index(key);
  if (!index) fail(where, fmt::format("unknown key (known: {})", daemon_keys()));
  kDaemonKeyAccess[*index].set(value, where, config, base);
}

// The keys a source's table may hold, by type; every other key is an error.
const std::map<std::string, std::vector<std::string>, std::less<>>& source_keys() {
  static const std::map<std::string, std::vector<std::string>, std::less<>> kKeys = {
      {"tcp", {"type", "listen", "connect", "reconnect_s", "max_connections", "idle_timeout_s"}},
      {"synthetic", {"type", "kind", "scans_per_lap", "seed", "rate_hz", "count"}},
      {"replay", {"type", "path", "speed", "loop", "calibration"}},
      {"udp",
       {"type", "listen", "reassembly_timeout_s", "max_scans_in_reassembly",
        "max_reassembly_bytes_per_sender", "max_reassembly_bytes", "receive_buffer_bytes"}},
      {"usb", {"type", "device", "serial", "interface", "endpoint", "transfer_bytes", "poll_s"}},
      {"igtl",
       {"type", "connect", "image_device", "transform_device", "max_transform_age_s", "reconnect_s",
        "clip", "modality"}},
      {"watch", {"type", "directory", "existing"}},
  };
  return kKeys;
}

std::string source_types() {
  std::string types;
  for (const auto& [type, keys] : source_keys())
    types += (types.empty() ? "\"" : ", \"") + type + "\"";
  return types;
}

std::filesystem::path required_path(const toml::table& table, std::string_view key,
                                    const Where& where, const std::filesystem::path& base,
                                    const std::string& type) {
  const toml::node* node = table.get(key);
  if (node == nullptr) fail(where, fmt::format("a {} source needs {} = \"PATH\"", type, key));
  const std::filesystem::path path = path_or_none(*node, where, base);
  if (path.empty()) fail(where, "must be a path");
  return path;
}

// `filter = true | false | {angle_step_deg, samples, length, step_px, threads}`.
std::optional<filter::StreamlineFilterParams> filter_params(const toml::node& node,
                                                            const Where& where) {
  if (node.is_boolean()) {
    return node.value<bool>().value() ? std::optional(filter::StreamlineFilterParams{})
                                      : std::nullopt;
  }
  const toml::table* table = node.as_table();
  if (table == nullptr) {
    fail(where,
         "must be true, false or a table {angle_step_deg, samples, length, step_px, threads}");
  }
  filter::StreamlineFilterParams params;
  for (const auto& [key, value] : *table) {
    const Where at{where.source, where.line, fmt::format("{}.{}", where.key, key.str())};
    if (key.str() == "angle_step_deg") {
      params.angle_step_deg = positive_number(value, at);
    } else if (key.str() == "samples") {
      params.samples = positive_integer(value, at, 64);
    } else if (key.str() == "length") {
      params.length = positive_integer(value, at, 64);
    } else if (key.str() == "step_px") {
      params.step_px = positive_number(value, at);
    } else if (key.str() == "threads") {
      params.threads = positive_integer(value, at, 256);
    } else {
      fail(at, "unknown key (known: angle_step_deg, samples, length, step_px, threads)");
    }
  }
  if (const io::Status valid = filter::validate(params); !valid) fail(where, valid.error().message);
  return params;
}

// `from`: the file (or "--source"); `line`: the table's line in the file.
SourceConfig parse_source(const toml::table& table, const std::string& from,
                          std::optional<int> line, const std::filesystem::path& base) {
  const std::string origin = line ? fmt::format("{}:{}", from, *line) : from;
  auto where = [&](std::string_view key) {
    const toml::node* node = table.get(key);
    const auto at =
        node && line ? std::optional<int>(static_cast<int>(node->source().begin.line)) : line;
    return Where{from, at, fmt::format("source.{}", key)};
  };
  const toml::node* type_node = table.get("type");
  if (type_node == nullptr) {
    fail(Where{from, line, "source"}, fmt::format("needs a type ({})", source_types()));
  }
  const std::string type = text(*type_node, where("type"), source_types().c_str());
  const auto keys = source_keys().find(type);
  if (keys == source_keys().end()) {
    fail(where("type"),
         fmt::format("unknown source type \"{}\" (known: {})", type, source_types()));
  }
  for (const auto& [key, value] : table) {
    if (key.str() == "filter") continue;  // every type may have one
    if (std::find(keys->second.begin(), keys->second.end(), key.str()) == keys->second.end()) {
      std::string known;
      for (const std::string& k : keys->second) known += (known.empty() ? "" : ", ") + k;
      fail(where(key.str()),
           fmt::format("unknown key for a {} source (known: {}, filter)", type, known));
    }
  }
  SourceConfig source{origin, TcpListenSource{}, std::nullopt};
  std::ostringstream written;
  written << toml::toml_formatter(table);  // a toml::table's keys are kept sorted
  source.identity = written.str();
  if (const toml::node* n = table.get("filter")) source.filter = filter_params(*n, where("filter"));
  if (type == "tcp") {
    const toml::node* listen = table.get("listen");
    const toml::node* connect = table.get("connect");
    if ((listen == nullptr) == (connect == nullptr)) {
      fail(where("listen"),
           "a tcp source needs either listen = \"ADDRESS:PORT\" (the daemon "
           "listens) or connect = \"HOST:PORT\" (it connects out)");
    }
    if (listen != nullptr) {
      if (table.get("reconnect_s") != nullptr) {
        fail(where("reconnect_s"), "only for a source that connects out (connect = ...)");
      }
      TcpListenSource server =
          endpoint(text(*listen, where("listen"), "ADDRESS:PORT"), where("listen"));
      if (const toml::node* n = table.get("max_connections")) {
        server.options.max_connections = positive_integer(*n, where("max_connections"), 65536);
      }
      if (const toml::node* n = table.get("idle_timeout_s")) {
        server.options.idle_timeout_s = non_negative_number(*n, where("idle_timeout_s"));
      }
      source.settings = server;
    } else {
      for (const char* key : {"max_connections", "idle_timeout_s"}) {
        if (table.get(key) != nullptr) {
          fail(where(key), "only for a source that listens (listen = ...)");
        }
      }
      const TcpListenSource to =
          endpoint(text(*connect, where("connect"), "HOST:PORT"), where("connect"));
      TcpConnectSource client;
      client.options.host = to.address;
      client.options.port = to.port;
      if (const toml::node* n = table.get("reconnect_s")) {
        client.options.reconnect_interval = std::chrono::milliseconds(
            static_cast<std::int64_t>(1e3 * positive_number(*n, where("reconnect_s"))));
      }
      source.settings = client;
    }
  } else if (type == "udp") {
    const toml::node* listen = table.get("listen");
    if (listen == nullptr) fail(where("listen"), "a udp source needs listen = \"ADDRESS:PORT\"");
    const TcpListenSource at =
        endpoint(text(*listen, where("listen"), "ADDRESS:PORT"), where("listen"));
    UdpListenSource udp{at.address, at.port, {}};
    if (const toml::node* n = table.get("reassembly_timeout_s")) {
      udp.options.reassembly.timeout_s = positive_number(*n, where("reassembly_timeout_s"));
    }
    if (const toml::node* n = table.get("max_scans_in_reassembly")) {
      udp.options.reassembly.max_scans_per_sender =
          positive_integer(*n, where("max_scans_in_reassembly"), 1024);
    }
    if (const toml::node* n = table.get("max_reassembly_bytes_per_sender")) {
      udp.options.reassembly.max_bytes_per_sender =
          positive_integer(*n, where("max_reassembly_bytes_per_sender"), 1u << 30);
    }
    if (const toml::node* n = table.get("max_reassembly_bytes")) {
      udp.options.reassembly.max_bytes =
          positive_integer(*n, where("max_reassembly_bytes"), 0xffffffffu);
    }
    if (const toml::node* n = table.get("receive_buffer_bytes")) {
      udp.options.receive_buffer_bytes =
          positive_integer(*n, where("receive_buffer_bytes"), 1u << 30);
    }
    source.settings = udp;
  } else if (type == "usb") {
    UsbSourceConfig usb;
    io::UsbSourceOptions& o = usb.options;
    const toml::node* device = table.get("device");
    if (device == nullptr)
      fail(where("device"), "a usb source needs device = \"VID:PID\" (hex, as lsusb prints)");
    auto id = io::parse_usb_device_id(text(*device, where("device"), "VID:PID"));
    if (!id) fail(where("device"), id.error().message);
    o.device = *id;
    if (const toml::node* n = table.get("serial"))
      o.serial = text(*n, where("serial"), "a serial number");
    if (const toml::node* n = table.get("interface")) {
      const auto value = n->value_exact<std::int64_t>();
      if (!n->is_integer() || *value < 0 || *value > 255)
        fail(where("interface"), "must be an integer from 0 to 255");
      o.interface_number = static_cast<std::uint8_t>(*value);
    }
    if (const toml::node* n = table.get("endpoint")) {
      const auto value = n->value_exact<std::int64_t>();
      if (!n->is_integer() || *value < 0x81 || *value > 0x8f) {
        fail(where("endpoint"), "must be a bulk IN endpoint address, 0x81 to 0x8f");
      }
      o.endpoint = static_cast<std::uint8_t>(*value);
    }
    if (const toml::node* n = table.get("transfer_bytes")) {
      o.transfer_bytes = positive_integer(*n, where("transfer_bytes"), 16u << 20);
      if (o.transfer_bytes % 512 != 0)
        fail(where("transfer_bytes"), "must be a multiple of 512 (the bulk packet size)");
    }
    if (const toml::node* n = table.get("poll_s"))
      o.poll_interval_s = positive_number(*n, where("poll_s"));
    source.settings = usb;
  } else if (type == "igtl") {
    IgtlSourceConfig igtl;
    io::IgtlClientOptions& o = igtl.options;
    if (const toml::node* n = table.get("connect")) {
      const std::string value = text(*n, where("connect"), "HOST or HOST:PORT");
      if (value.find(':') == std::string::npos) {
        o.host = value;
      } else {
        const TcpListenSource to = endpoint(value, where("connect"));
        o.host = to.address;
        o.port = to.port;
      }
    }
    if (const toml::node* n = table.get("image_device")) {
      o.image_device = text(*n, where("image_device"), "a device name, \"\" for any");
    }
    if (const toml::node* n = table.get("transform_device")) {
      o.transform_device = text(*n, where("transform_device"), "a device name, \"\" for none");
    }
    if (const toml::node* n = table.get("max_transform_age_s")) {
      o.max_transform_age_s = positive_number(*n, where("max_transform_age_s"));
    }
    if (const toml::node* n = table.get("reconnect_s")) {
      o.reconnect_interval = std::chrono::milliseconds(
          static_cast<std::int64_t>(1e3 * positive_number(*n, where("reconnect_s"))));
    }
    if (const toml::node* n = table.get("clip")) {
      const toml::array* clip = n->as_array();
      if (clip == nullptr || clip->size() != 4) {
        fail(where("clip"), "must be [x, y, width, height] in pixels");
      }
      std::array<std::uint32_t, 4> v{};
      for (std::size_t i = 0; i < 4; ++i) {
        const toml::node* e = clip->get(i);
        const auto value = e ? e->value_exact<std::int64_t>() : std::nullopt;
        if (!value || *value < 0 || *value > 1 << 20) {
          fail(where("clip"), "must be [x, y, width, height], integers ≥ 0");
        }
        v[i] = static_cast<std::uint32_t>(*value);
      }
      o.valid_extent = io::PixelRect{v[0], v[1], v[2], v[3]};
    }
    if (const toml::node* n = table.get("modality")) {
      constexpr const char* kAccepted = R"("ultrasound", "sonar", "other" or "unknown")";
      const std::string value = text(*n, where("modality"), kAccepted);
      const auto modality = io::parse_modality(value);
      if (!modality)
        fail(where("modality"), fmt::format("is \"{}\" (must be {})", value, kAccepted));
      o.modality = *modality;
    }
    source.settings = igtl;
  } else if (type == "synthetic") {
    SyntheticSourceConfig synthetic;
    io::SyntheticSourceOptions& o = synthetic.options;
    if (const toml::node* n = table.get("kind")) {
      const auto kind = io::parse_synthetic_kind(text(*n, where("kind"), "sonar or ultrasound"));
      if (!kind) fail(where("kind"), "must be \"sonar\" or \"ultrasound\"");
      o.kind = *kind;
    }
    if (const toml::node* n = table.get("scans_per_lap")) {
      o.scans_per_lap = positive_integer(*n, where("scans_per_lap"), 1u << 20);
      if (o.scans_per_lap < 2) fail(where("scans_per_lap"), "must be at least 2");
    }
    if (const toml::node* n = table.get("seed")) {
      o.seed = positive_integer(*n, where("seed"), 0xffffffffu);
    }
    if (const toml::node* n = table.get("rate_hz"))
      o.rate_hz = positive_number(*n, where("rate_hz"));
    if (const toml::node* n = table.get("count")) {
      o.count = positive_integer(*n, where("count"), 0xffffffffu);
    }
    source.settings = synthetic;
  } else if (type == "replay") {
    ReplaySourceConfig replay;
    replay.path = required_path(table, "path", where("path"), base, type);
    if (const toml::node* n = table.get("speed")) {
      replay.options.speed = non_negative_number(*n, where("speed"));
    }
    if (const toml::node* n = table.get("loop")) replay.options.loop = boolean(*n, where("loop"));
    if (table.get("calibration") != nullptr) {
      replay.options.recording.calibration =
          required_path(table, "calibration", where("calibration"), base, type);
    }
    source.settings = replay;
  } else if (type == "watch") {
    WatchSourceConfig watch;
    watch.directory = required_path(table, "directory", where("directory"), base, type);
    if (const toml::node* n = table.get("existing")) {
      watch.options.ingest_existing = boolean(*n, where("existing"));
    }
    source.settings = watch;
  }
  return source;
}

}  // namespace

DaemonConfig default_daemon_config() {
  DaemonConfig config;
  config.render.capacity = 256;
  return config;
}

void apply_daemon_config_file(const std::filesystem::path& file, DaemonConfig& config) {
  apply_render_config_file(file, config.render);
  auto parsed = io::parse_toml_file(file);  // parsed without error above, unless it changed
  if (!parsed) throw ConfigError(parsed.error().message);
  const toml::table& table = parsed.value();
  const std::filesystem::path base = file.parent_path();
  for (const auto& [section, node] : table) {
    const std::string name(section.str());
    const int line = static_cast<int>(node.source().begin.line);
    if (name == "source") {
      const toml::array* sources = node.as_array();
      if (sources == nullptr) {
        fail({file.string(), line, "source"}, "sources are [[source]] tables");
      }
      for (const toml::node& entry : *sources) {
        const toml::table* source = entry.as_table();
        const int at = static_cast<int>(entry.source().begin.line);
        if (source == nullptr) fail({file.string(), at, "source"}, "sources are [[source]] tables");
        config.sources.push_back(parse_source(*source, file.string(), at, base));
      }
      continue;
    }
    if (!is_daemon_section(name)) continue;  // a render section, applied above
    const toml::table* keys = node.as_table();
    if (keys == nullptr)
      fail({file.string(), line, name}, fmt::format("must be a section [{}]", name));
    for (const auto& [key, value] : *keys) {
      const std::string full = fmt::format("{}.{}", name, key.str());
      apply(full, value, {file.string(), static_cast<int>(value.source().begin.line), full}, config,
            base);
    }
  }
  config.decoder.scan = config.render.limits;
}

void apply_daemon_override(std::string_view assignment, DaemonConfig& config) {
  const auto equals = assignment.find('=');
  const std::string key(assignment.substr(0, std::min(equals, assignment.size())));
  const std::string section = key.substr(0, key.find('.'));
  if (!is_daemon_section(section) || equals == std::string_view::npos) {
    apply_render_override(assignment, config.render);
    config.decoder.scan = config.render.limits;
    return;
  }
  if (section == "source") {
    throw ConfigError(
        fmt::format("--set {}: sources are added with --source '{{type = ...}}'", assignment));
  }
  const toml::table parsed = parse_assigned_value(assignment.substr(equals + 1));
  apply(key, *parsed.get("value"), {"--set", std::nullopt, key}, config,
        std::filesystem::current_path());
}

void add_daemon_source(std::string_view inline_table, DaemonConfig& config) {
  auto parsed = io::parse_toml("value = " + std::string(inline_table), "--source");
  if (!parsed) {
    throw ConfigError(
        fmt::format("--source {}: not a TOML inline table ({}; an inline table is one line: "
                    "'{{type = \"tcp\", listen = \"127.0.0.1:5600\"}}')",
                    inline_table, parsed.error().message));
  }
  const toml::table* table = parsed.value().get("value")->as_table();
  if (table == nullptr) {
    throw ConfigError(
        fmt::format("--source {}: expected a TOML inline table, e.g. '{{type = \"tcp\", listen = "
                    "\"127.0.0.1:5600\"}}'",
                    inline_table));
  }
  config.sources.push_back(
      parse_source(*table, "--source", std::nullopt, std::filesystem::current_path()));
}

}  // namespace echoslice::daemon
