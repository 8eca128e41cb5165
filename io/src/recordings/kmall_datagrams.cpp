// Parsing of the KMALL datagrams the reader uses: which versions are known, the #MWC ping
// layout, and the key-value entries of the #IIP installation text.

#include "kmall_datagrams.hpp"

#include <cmath>
#include <sstream>

#include <fmt/format.h>

namespace echoslice::io::detail {

std::optional<int> known_version(const std::string& type) {
  if (type == "#MWC") return 2;
  if (type == "#SPO") return 0;
  if (type == "#SKM") return 1;
  if (type == "#IIP") return 0;
  return std::nullopt;
}

Result<MwcContents> parse_mwc(const KmallDatagram& b, bool with_amplitudes,
                              const std::string& where) {
  MwcContents out;
  KmallPing& ping = out.ping;
  const std::size_t end = b.size() - 4;  // the repeated length
  auto short_of = [&](const char* part) {
    return Error{
        fmt::format("{}: #MWC ends inside its {} (datagram of {} bytes)", where, part, b.size())};
  };
  ping.time_s = header_time_s(b);
  std::size_t o = kHeaderBytes;
  if (!b.has(o, 4)) return short_of("partition");
  const std::uint16_t parts = b.u16(o);
  if (parts > 1) {
    return Error{fmt::format(
        "{}: #MWC is part {} of {} of a ping (partitioned datagrams are joined before logging; "
        "this one was not)",
        where, b.u16(o + 2), parts)};
  }
  o += 4;
  if (!b.has(o, 12)) return short_of("common part");
  const std::uint16_t common_bytes = b.u16(o);
  ping.ping_count = b.u16(o + 2);
  ping.rx_fans = b.u8(o + 4);
  ping.rx_fan_index = b.u8(o + 5);
  ping.rx_transducer_index = b.u8(o + 9);
  o += common_bytes;
  if (!b.has(o, 12)) return short_of("tx info");
  const std::uint16_t tx_bytes = b.u16(o);
  const std::uint16_t sectors = b.u16(o + 2);
  const std::uint16_t sector_bytes = b.u16(o + 4);
  ping.heave_m = b.f32(o + 8);
  o += tx_bytes + static_cast<std::size_t>(sectors) * sector_bytes;
  if (!b.has(o, 16)) return short_of("rx info");
  const std::uint16_t rx_bytes = b.u16(o);
  const std::uint16_t beams = b.u16(o + 2);
  const std::uint8_t beam_entry_bytes = b.u8(o + 4);
  ping.phase_flag = b.u8(o + 5);
  ping.sample_rate_hz = b.f32(o + 8);
  ping.sound_speed_m_s = b.f32(o + 12);
  o += rx_bytes;
  if (beam_entry_bytes < 12) {
    return Error{fmt::format("{}: #MWC beam entries of {} bytes (at least 12 expected)", where,
                             beam_entry_bytes)};
  }
  const std::size_t phase_bytes = ping.phase_flag == 1 ? 1 : ping.phase_flag == 2 ? 2 : 0;
  ping.beam_angles_deg.reserve(beams);
  for (std::uint16_t beam = 0; beam < beams; ++beam) {
    if (!b.has(o, beam_entry_bytes) || o + beam_entry_bytes > end) {
      return short_of(fmt::format("beam {} of {}", beam, beams).c_str());
    }
    ping.beam_angles_deg.push_back(b.f32(o));
    ping.start_samples.push_back(b.u16(o + 4));
    // detectedRangeInSamples, or detectedRangeInSamplesHighResolution (offset 12) where the
    // entry is long enough to hold it.
    const std::uint16_t detected = b.u16(o + 6);
    const float detected_fine = beam_entry_bytes >= 16 ? b.f32(o + 12) : 0.0f;
    ping.detected_samples.push_back(detected > 0 && std::isfinite(detected_fine) &&
                                            std::floor(detected_fine) == detected
                                        ? detected_fine
                                        : static_cast<float>(detected));
    const std::uint16_t samples = b.u16(o + 10);
    ping.sample_counts.push_back(samples);
    o += beam_entry_bytes;
    if (o + static_cast<std::size_t>(samples) * (1 + phase_bytes) > end) {
      return short_of(fmt::format("samples of beam {} of {}", beam, beams).c_str());
    }
    if (with_amplitudes) {
      const auto* first = reinterpret_cast<const std::int8_t*>(b.data() + o);
      out.amplitudes.emplace_back(first, first + samples);
    }
    o += static_cast<std::size_t>(samples) * (1 + phase_bytes);
  }
  return out;
}

std::map<std::string, std::string> iip_entry(const std::string& text, const std::string& name) {
  std::map<std::string, std::string> out;
  const std::string key = name + ":";
  std::size_t at = 0;
  for (;; ++at) {
    at = text.find(key, at);
    if (at == std::string::npos) return out;
    if (at == 0 || text[at - 1] == ',' || text[at - 1] == '\n' || text[at - 1] == '\r') break;
  }
  const std::size_t begin = at + key.size();
  const std::size_t stop = text.find(',', begin);
  const std::string body =
      text.substr(begin, stop == std::string::npos ? std::string::npos : stop - begin);
  std::istringstream in(body);
  std::string pair;
  while (std::getline(in, pair, ';')) {
    const std::size_t eq = pair.find('=');
    if (eq != std::string::npos) out[pair.substr(0, eq)] = pair.substr(eq + 1);
  }
  return out;
}

}  // namespace echoslice::io::detail
