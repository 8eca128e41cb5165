// The KMALL reader: indexes every datagram of the .kmall and .kmwcd, keeps the pings, fixes,
// attitude and installation, and builds each ping's scan from its #MWC amplitudes.

#include "echoslice/io/recordings/kmall_reader.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <numeric>
#include <optional>

#include <fmt/format.h>
#include <glm/mat3x3.hpp>
#include <glm/mat4x4.hpp>

#include "echoslice/io/core/little_endian.hpp"
#include "echoslice/io/core/timestamp_order.hpp"
#include "kmall_datagrams.hpp"
#include "kmall_navigation.hpp"
#include "recording_support.hpp"

namespace echoslice::io {

namespace {

constexpr std::uint32_t kLargestDatagram = 64u << 20;  // far above any real one

}  // namespace

void KmallReader::index_file(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::error_code ec;
  const std::uint64_t file_size = std::filesystem::file_size(file, ec);
  std::uint64_t offset = 0;
  while (offset < file_size) {
    std::uint8_t head[detail::kHeaderBytes] = {};
    in.seekg(static_cast<std::streamoff>(offset));
    in.read(reinterpret_cast<char*>(head), detail::kHeaderBytes);
    const auto got = static_cast<std::size_t>(in.gcount());
    std::string type = "(unknown)";
    if (got >= 8) type = std::string(reinterpret_cast<const char*>(head + 4), 4);
    std::uint32_t size = 0;
    if (got >= 4) size = load_little<std::uint32_t>(head);
    if (got < detail::kHeaderBytes) {
      problems_.push_back(fmt::format(
          "{}: truncated at byte {}: datagram {} has {} of its 20 header bytes (the file ends; "
          "what came before is kept)",
          file.string(), offset, type, got));
      if (type == "#MWC") ++skipped_pings_;
      return;
    }
    const bool type_ok = type[0] == '#' && std::all_of(type.begin() + 1, type.end(), [](char c) {
                           return (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9');
                         });
    if (!type_ok || size < detail::kHeaderBytes + 4 || size > kLargestDatagram) {
      problems_.push_back(fmt::format(
          "{}: at byte {}: no datagram there (type \"{}\", length {}; a datagram starts with "
          "its length ≥ 24 and a type #XXX); reading stops, what came before is kept",
          file.string(), offset, type_ok ? type : fmt::format("{:?}", type), size));
      return;
    }
    if (offset + size > file_size) {
      problems_.push_back(fmt::format(
          "{}: truncated at byte {}: datagram {} at byte {} needs {} bytes, the file holds {} "
          "of them (what came before is kept)",
          file.string(), file_size, type, offset, size, file_size - offset));
      if (type == "#MWC") ++skipped_pings_;
      return;
    }
    const int version = head[8];
    const std::string where = fmt::format("{}: byte {}", file.string(), offset);
    const std::optional<int> known = detail::known_version(type);
    if (!known) {
      ++ignored_[type];
    } else if (version > *known) {
      ++unknown_[fmt::format("{} v{}", type, version)];
      if (type == "#MWC") ++skipped_pings_;
    } else {
      std::vector<std::uint8_t> data(size);
      in.seekg(static_cast<std::streamoff>(offset));
      in.read(reinterpret_cast<char*>(data.data()), size);
      detail::KmallDatagram b(std::move(data));
      if (b.u32(size - 4) != size) {
        problems_.push_back(fmt::format(
            "{}: datagram {} of {} bytes ends with length {} (the two must agree); reading "
            "stops, what came before is kept",
            where, type, size, b.u32(size - 4)));
        if (type == "#MWC") ++skipped_pings_;
        return;
      }
      if (type == "#MWC") {
        auto parsed = detail::parse_mwc(b, false, where);
        if (!parsed) {
          problems_.push_back(parsed.error().message);
          ++skipped_pings_;
        } else {
          parsed->ping.file = file;
          parsed->ping.offset = offset;
          parsed->ping.size = size;
          pings_.push_back(std::move(parsed->ping));
        }
      } else if (type == "#SPO") {
        const std::size_t common = b.has(20, 2) ? b.u16(20) : 0;
        const std::size_t o = detail::kHeaderBytes + common;
        if (common < 8 || !b.has(o, 40)) {
          problems_.push_back(fmt::format("{}: #SPO too short for its position fields", where));
        } else if (b.u16(24) & 0x10) {
          ++ignored_["#SPO (status: invalid data)"];
        } else {
          KmallPosition p;
          p.time_s = b.u32(o) + b.u32(o + 4) * 1e-9;
          if (p.time_s == 0.0) p.time_s = detail::header_time_s(b);
          p.latitude_deg = b.f64(o + 12);
          p.longitude_deg = b.f64(o + 20);
          p.speed_m_s = b.f32(o + 28);
          p.course_deg = b.f32(o + 32);
          if (std::abs(p.latitude_deg) > 90.0 || std::abs(p.longitude_deg) > 180.0 ||
              !std::isfinite(p.latitude_deg) || !std::isfinite(p.longitude_deg)) {
            ++ignored_["#SPO (position unavailable)"];
          } else {
            positions_.push_back(p);
          }
        }
      } else if (type == "#SKM") {
        if (!b.has(20, 12)) {
          problems_.push_back(fmt::format("{}: #SKM too short for its info part", where));
        } else {
          const std::size_t info = b.u16(20);
          const std::size_t count = b.u16(26);
          const std::size_t stride = b.u16(28);
          for (std::size_t i = 0; i < count; ++i) {
            const std::size_t o = detail::kHeaderBytes + info + i * stride;
            if (stride < 56 || !b.has(o, 56) || o + 56 > size - 4) {
              problems_.push_back(fmt::format("{}: #SKM sample {} of {} lies beyond the datagram",
                                              where, i, count));
              break;
            }
            // Bits 1–3: roll and pitch, heading, heave invalid.
            if (b.u32(o + 16) & 0x0e) {
              ++ignored_["#SKM samples (status: attitude invalid)"];
              continue;
            }
            KmallAttitude a;
            a.time_s = b.u32(o + 8) + b.u32(o + 12) * 1e-9;
            a.roll_deg = b.f32(o + 40);
            a.pitch_deg = b.f32(o + 44);
            a.heading_deg = b.f32(o + 48);
            a.heave_m = b.f32(o + 52);
            attitudes_.push_back(a);
          }
        }
      } else if (type == "#IIP" && !have_installation_) {
        const std::size_t start = detail::kHeaderBytes + 6;
        std::string text(reinterpret_cast<const char*>(b.data() + start), size - 4 - start);
        text = text.substr(0, text.find('\0'));
        installation_.text = text;
        for (const char* name :
             {"TRAI_HD1", "TRAI_HD2", "TRAI_RX1", "TRAI_RX2", "TRAI_TX1", "TRAI_TX2"}) {
          auto entry = detail::iip_entry(text, name);
          auto number = [&](const char* key) {
            auto it = entry.find(key);
            auto value = it == entry.end() ? std::nullopt : detail::parse_double(it->second);
            return value.value_or(0.0);
          };
          if (!entry.empty())
            installation_.transducers_m[name] = {number("X"), number("Y"), number("Z")};
        }
        if (auto emxi = detail::iip_entry(text, "EMXI"); emxi.count("SWLZ")) {
          installation_.water_line_z_m = detail::parse_double(emxi["SWLZ"]).value_or(0.0);
        }
        have_installation_ = true;
      }
    }
    offset += size;
  }
}

Result<KmallReader> KmallReader::open(const std::filesystem::path& file) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(file, ec)) {
    return Error{fmt::format("{}: no such file", file.string())};
  }
  KmallReader reader;
  std::filesystem::path kmall = file;
  std::filesystem::path kmwcd = file;
  if (file.extension() == ".kmwcd") {
    kmall.replace_extension(".kmall");
  } else {
    kmwcd.replace_extension(".kmwcd");
  }
  for (const std::filesystem::path& f : {kmall, kmwcd}) {
    if (std::filesystem::is_regular_file(f, ec)) reader.files_.push_back(f);
  }
  for (const std::filesystem::path& f : reader.files_) reader.index_file(f);

  // The .kmwcd repeats some of the .kmall's sensor datagrams; each fix and sample once.
  auto by_time = [](const auto& a, const auto& b) { return a.time_s < b.time_s; };
  auto same_time = [](const auto& a, const auto& b) {
    return std::abs(a.time_s - b.time_s) < 1e-6;
  };
  std::stable_sort(reader.positions_.begin(), reader.positions_.end(), by_time);
  reader.positions_.erase(
      std::unique(reader.positions_.begin(), reader.positions_.end(), same_time),
      reader.positions_.end());
  std::stable_sort(reader.attitudes_.begin(), reader.attitudes_.end(), by_time);
  reader.attitudes_.erase(
      std::unique(reader.attitudes_.begin(), reader.attitudes_.end(), same_time),
      reader.attitudes_.end());
  // A ping logged in both files is the same ping.
  std::stable_sort(reader.pings_.begin(), reader.pings_.end(), by_time);
  reader.pings_.erase(std::unique(reader.pings_.begin(), reader.pings_.end(),
                                  [](const KmallPing& a, const KmallPing& b) {
                                    return a.ping_count == b.ping_count &&
                                           a.rx_fan_index == b.rx_fan_index &&
                                           std::abs(a.time_s - b.time_s) < 1e-6;
                                  }),
                      reader.pings_.end());

  if (reader.pings_.empty()) {
    std::vector<std::string> names;
    for (const auto& f : reader.files_) names.push_back(f.filename().string());
    std::string why = reader.problems_.empty() ? "" : "; " + reader.problems_.front();
    return Error{fmt::format(
        "{}: no water-column ping (#MWC) in {} (water column is logged in the .kmwcd beside "
        "the .kmall){}",
        file.string(), fmt::join(names, ", "), why)};
  }
  if (!reader.positions_.empty()) {
    reader.origin_lat_deg_ = reader.positions_.front().latitude_deg;
    reader.origin_lon_deg_ = reader.positions_.front().longitude_deg;
    for (const KmallPosition& p : reader.positions_) {
      reader.positions_en_m_.push_back(reader.east_north_m(p.latitude_deg, p.longitude_deg));
    }
  } else {
    reader.warnings_.push_back(
        fmt::format("{}: no #SPO position; every ping is placed at the origin", file.string()));
  }
  if (reader.attitudes_.empty()) {
    reader.warnings_.push_back(fmt::format(
        "{}: no #SKM attitude; pings are level, heading north, heave from #MWC", file.string()));
  }
  if (!reader.have_installation_) {
    reader.warnings_.push_back(fmt::format(
        "{}: no #IIP installation parameters; the transducer is taken to sit at the vessel "
        "reference point",
        file.string()));
  }
  for (const auto& [type, count] : reader.unknown_) {
    reader.warnings_.push_back(
        fmt::format("{}: {} datagram{} {} skipped (a newer version than this reader knows)",
                    file.string(), count, count == 1 ? "" : "s", type));
  }
  // Unwrapped ping counters (the recorded one is 16 bits).
  std::uint64_t sequence = reader.pings_.front().ping_count;
  for (std::size_t i = 0; i < reader.pings_.size(); ++i) {
    if (i > 0) {
      sequence +=
          static_cast<std::uint16_t>(reader.pings_[i].ping_count - reader.pings_[i - 1].ping_count);
    }
    reader.sequences_.push_back(sequence);
  }
  return reader;
}

ScanMetadata kmall_scan_metadata(const KmallOptions& options) {
  return {Modality::Sonar,
          DbScale{DbQuantity::Amplitude, options.db_range.min_db, options.db_range.max_db}};
}

Result<Scan> KmallReader::scan(std::size_t ping_index, const KmallOptions& options) const {
  const KmallPing& info = pings_.at(ping_index);
  const std::string where =
      fmt::format("{}: byte {}: #MWC ping {}", info.file.string(), info.offset, info.ping_count);
  std::vector<std::uint8_t> data(info.size);
  {
    std::ifstream in(info.file, std::ios::binary);
    in.seekg(static_cast<std::streamoff>(info.offset));
    in.read(reinterpret_cast<char*>(data.data()), info.size);
    if (static_cast<std::size_t>(in.gcount()) != info.size) {
      return Error{fmt::format("{}: the file changed since it was opened", where)};
    }
  }
  auto parsed = detail::parse_mwc(detail::KmallDatagram(std::move(data)), true, where);
  if (!parsed) return parsed.error();
  const KmallPing& ping = parsed->ping;
  const std::size_t beams = ping.beam_angles_deg.size();
  if (beams == 0) return Error{fmt::format("{}: no beams", where)};
  if (!(ping.sample_rate_hz > 0.0) || !(ping.sound_speed_m_s > 0.0)) {
    return Error{fmt::format("{}: sample rate {} Hz and sound speed {} m/s must be positive", where,
                             ping.sample_rate_hz, ping.sound_speed_m_s)};
  }
  // Columns by increasing fan angle φ = −(angle re vertical): +φ is starboard.
  std::vector<std::size_t> order(beams);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return ping.beam_angles_deg[a] > ping.beam_angles_deg[b];
  });
  FanGeometry fan;
  std::uint32_t rows = 0;
  for (std::size_t c = 0; c < beams; ++c) {
    fan.beam_angles_deg.push_back(-static_cast<double>(ping.beam_angles_deg[order[c]]));
    if (c > 0 && !(fan.beam_angles_deg[c] > fan.beam_angles_deg[c - 1])) {
      return Error{fmt::format("{}: beams {} and {} point the same way ({}°)", where, order[c - 1],
                               order[c], ping.beam_angles_deg[order[c]])};
    }
    rows =
        std::max<std::uint32_t>(rows, ping.start_samples[order[c]] + ping.sample_counts[order[c]]);
  }
  if (rows == 0) return Error{fmt::format("{}: every beam has 0 samples", where)};
  const auto edges = fan_edge_angles_deg(fan);
  fan.angle_start_deg = edges[0];
  fan.angle_stop_deg = edges[1];
  // Sample s spans ranges [s, s + 1)·c / (2·fs) from the transducer.
  const double sample_m = ping.sound_speed_m_s / (2.0 * ping.sample_rate_hz);
  fan.range_start_m = 0.0;
  fan.range_stop_m = rows * sample_m;

  auto nav = navigation(ping);
  if (!nav) return nav.error();
  Scan scan;
  scan.sequence = sequences_.at(ping_index);
  scan.timestamp_s = ping.time_s;
  // Plane x → starboard, plane y → down, plane normal → forward; the beam angles are re
  // vertical (roll already applied by the beamformer), so heading and pitch turn the fan.
  const glm::dmat3 to_ned = detail::vessel_to_ned(0.0, nav->pitch_deg, nav->heading_deg);
  const glm::dvec3 x = detail::ned_to_enu(to_ned * glm::dvec3(0, 1, 0));
  const glm::dvec3 y = detail::ned_to_enu(to_ned * glm::dvec3(0, 0, 1));
  const glm::dvec3 z = detail::ned_to_enu(to_ned * glm::dvec3(1, 0, 0));
  scan.pose = glm::dmat4(glm::dvec4(x, 0), glm::dvec4(y, 0), glm::dvec4(z, 0),
                         glm::dvec4(nav->transducer_enu_m, 1));
  scan.geometry = fan;
  scan.metadata = kmall_scan_metadata(options);
  scan.pixel_format = options.pixel_format == PixelFormat::F32 ? PixelFormat::F32 : PixelFormat::U8;
  scan.width = static_cast<std::uint32_t>(beams);
  scan.height = rows;
  const std::size_t bpp = bytes_per_pixel(scan.pixel_format);
  scan.pixels.assign(static_cast<std::size_t>(beams) * rows * bpp, 0);
  // int8 in 0.5 dB steps; −128 is "no sample" and stays clear like the padding.
  std::array<float, 256> lut{};
  for (int a = -127; a <= 127; ++a)
    lut[static_cast<std::size_t>(a + 128)] = options.db_range.intensity(0.5 * a);
  for (std::size_t c = 0; c < beams; ++c) {
    const std::size_t beam = order[c];
    const std::vector<std::int8_t>& amplitudes = parsed->amplitudes[beam];
    const std::size_t start = ping.start_samples[beam];
    for (std::size_t s = 0; s < amplitudes.size(); ++s) {
      const float value = lut[static_cast<std::size_t>(amplitudes[s] + 128)];
      const std::size_t p = ((start + s) * beams + c) * bpp;
      if (scan.pixel_format == PixelFormat::U8) {
        scan.pixels[p] = static_cast<std::uint8_t>(std::lround(value * 255.0f));
      } else {
        std::memcpy(scan.pixels.data() + p, &value, sizeof value);
      }
    }
  }
  // The sounder's own bottom, per column, as a range like the rows': the sample numbered s
  // is row s, drawn at its centre (s + ½) · c / (2·fs), so detection n lies at (n + ½) ·
  // c / (2·fs).
  scan.bottom_range_m.resize(beams);
  for (std::size_t c = 0; c < beams; ++c) {
    const float detected = ping.detected_samples[order[c]];
    scan.bottom_range_m[c] = detected > 0 ? static_cast<float>((detected + 0.5) * sample_m)
                                          : std::numeric_limits<float>::quiet_NaN();
  }
  return scan;
}

SurveyReadReport KmallReader::read(const KmallOptions& options,
                                   const std::function<void(Scan&&)>& on_scan,
                                   const std::function<void(std::size_t)>& on_progress,
                                   const ValidationLimits& limits, std::stop_token stop) const {
  SurveyReadReport report;
  report.warnings = warnings_;
  report.problems = problems_;
  report.skipped = skipped_pings_;
  TimestampOrder order;
  double worst_extrapolation_s = 0.0;
  for (std::size_t i = 0; i < pings_.size(); ++i) {
    if (stop.stop_requested()) break;
    const KmallPing& ping = pings_[i];
    const std::string where =
        fmt::format("{}: byte {}: #MWC ping {}", ping.file.string(), ping.offset, ping.ping_count);
    if (ping.rx_fan_index > 0) {
      report.problems.push_back(
          fmt::format("{}: rx fan {} of {} skipped (one scan per ping: the first fan)", where,
                      ping.rx_fan_index + 1, ping.rx_fans));
      ++report.skipped;
    } else if (auto scan = this->scan(i, options); !scan) {
      report.problems.push_back(scan.error().message);
      ++report.skipped;
    } else {
      if (auto nav = navigation(ping); nav) {
        worst_extrapolation_s = std::max(worst_extrapolation_s, nav->position_extrapolated_s);
      }
      detail::admit_scan(std::move(scan.value()), where, order, limits, report, on_scan);
    }
    if (on_progress) on_progress(i + 1);
  }
  if (worst_extrapolation_s > 1.0) {
    report.warnings.push_back(fmt::format(
        "{}: some pings lie up to {:.1f} s outside the #SPO fixes; their positions are dead "
        "reckoned from the nearest fix",
        files_.front().string(), worst_extrapolation_s));
  }
  return report;
}

}  // namespace echoslice::io
