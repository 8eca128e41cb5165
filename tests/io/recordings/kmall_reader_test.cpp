// Kongsberg KMALL water column: the shipped EM2040 and EM2042 recordings (ping, beam and sample
// counts, angles, the vessel track against the #SPO fixes), cut-off and edited copies, and the
// dB-to-intensity mapping.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <numeric>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <glm/geometric.hpp>

#include "echoslice/io/recordings/kmall_reader.hpp"
#include "echoslice/io/recordings/sonar_amplitude.hpp"
#include "fixtures/shared_data.hpp"
#include "fixtures/temp_dir.hpp"

namespace echoslice::io {
namespace {

using ::testing::HasSubstr;
using testing::read_file;
using testing::shared_data_dir;
using testing::TempDir;
using testing::write_file;

const std::string kEm2040 = "sonar/kmall/em2040-tampa-bay";
const std::string kEm2042 = "sonar/kmall/em2042-ostend";

KmallReader open_or_die(const std::filesystem::path& file) {
  auto reader = KmallReader::open(file);
  EXPECT_TRUE(reader.ok()) << reader.error().message;
  return std::move(reader.value());
}

std::vector<Scan> all_scans(const KmallReader& reader, SurveyReadReport* report = nullptr,
                            KmallOptions options = {}) {
  std::vector<Scan> scans;
  SurveyReadReport r = reader.read(options, [&](Scan&& scan) { scans.push_back(std::move(scan)); });
  if (report) *report = r;
  return scans;
}

TEST(DbRange, MapsLinearlyAndClamps) {
  const DbRange range{-40.0, 20.0};
  EXPECT_FLOAT_EQ(range.intensity(-40.0), 0.0f);
  EXPECT_FLOAT_EQ(range.intensity(20.0), 1.0f);
  EXPECT_FLOAT_EQ(range.intensity(-10.0), 0.5f);
  EXPECT_FLOAT_EQ(range.intensity(-64.0), 0.0f);
  EXPECT_FLOAT_EQ(range.intensity(63.5), 1.0f);
  auto parsed = parse_db_range("-30,10");
  ASSERT_TRUE(parsed.ok());
  EXPECT_EQ(parsed.value(), (DbRange{-30.0, 10.0}));
  for (const char* bad : {"10,-30", "-30", "a,b", "5,5"}) {
    auto wrong = parse_db_range(bad);
    ASSERT_FALSE(wrong.ok()) << bad;
    EXPECT_THAT(wrong.error().message, HasSubstr("must be MIN,MAX in decibels with MIN < MAX"));
  }
}

TEST(Kmall, Em2040HasSixPingsOf256BeamsOverPlusMinus45Degrees) {
  ECHOSLICE_REQUIRE_SHARED_DATA(kEm2040 + ".kmall");
  const auto reader = open_or_die(shared_data_dir() / (kEm2040 + ".kmall"));
  ASSERT_EQ(reader.files().size(), 2u);  // the .kmwcd beside it was found
  ASSERT_EQ(reader.pings().size(), 6u);
  EXPECT_TRUE(reader.problems().empty());
  for (std::size_t i = 0; i < 6; ++i) {
    const KmallPing& ping = reader.pings()[i];
    EXPECT_EQ(ping.ping_count, 64047 + i);
    ASSERT_EQ(ping.beam_angles_deg.size(), 256u);
    EXPECT_NEAR(ping.beam_angles_deg.front(), 45.057, 0.001);  // beam 0: port
    EXPECT_NEAR(ping.beam_angles_deg.back(), -45.057, 0.001);
    for (std::size_t b = 0; b < 256; ++b) {
      EXPECT_EQ(ping.sample_counts[b], 378u);
      EXPECT_EQ(ping.start_samples[b], 0u);
    }
    EXPECT_NEAR(ping.sound_speed_m_s, 1550.331, 0.001);
    EXPECT_NEAR(ping.sample_rate_hz, 58823.53, 0.01);
  }
  EXPECT_NEAR(reader.pings()[0].time_s, 1722009373.970094, 1e-6);
  // #MRZ (bathymetry), #IOP, #SVP, ... are not needed and are counted, not read.
  EXPECT_EQ(reader.ignored().at("#MRZ"), 25u);

  SurveyReadReport report;
  const std::vector<Scan> scans = all_scans(reader, &report);
  EXPECT_EQ(report.accepted, 6u);
  EXPECT_EQ(report.skipped, 0u);
  ASSERT_EQ(scans.size(), 6u);
  const Scan& s = scans[0];
  EXPECT_EQ(s.width, 256u);   // beams are columns
  EXPECT_EQ(s.height, 378u);  // samples are rows
  const auto& fan = std::get<FanGeometry>(s.geometry);
  ASSERT_EQ(fan.beam_angles_deg.size(), 256u);
  // Columns by increasing angle toward starboard: column 0 is beam 255.
  EXPECT_NEAR(fan.beam_angles_deg.front(), -45.057, 0.001);
  EXPECT_NEAR(fan.beam_angles_deg.back(), 45.057, 0.001);
  // Range: 378 samples of c / (2 fs) = 1550.331 / 117647.06 m.
  EXPECT_NEAR(fan.range_stop_m, 378 * 1550.331 / (2 * 58823.53), 1e-4);
  EXPECT_EQ(s.sequence, 64047u);
}

TEST(Kmall, Em2042SampleCountsChangeFromPingToPingAndShortBeamsArePaddedClear) {
  ECHOSLICE_REQUIRE_SHARED_DATA(kEm2042 + ".kmall");
  const auto reader = open_or_die(shared_data_dir() / (kEm2042 + ".kmwcd"));
  ASSERT_EQ(reader.pings().size(), 5u);
  // Per ping: fewest and most samples per beam, and the outermost beam angles.
  const std::vector<std::array<double, 4>> expected = {{208, 418, 59.955, -60.045},
                                                       {190, 450, 65.0, -65.0},
                                                       {252, 598, 65.0, -65.0},
                                                       {208, 416, 59.955, -60.045},
                                                       {186, 442, 65.0, -65.0}};
  const std::vector<Scan> scans = all_scans(reader);
  ASSERT_EQ(scans.size(), 5u);
  for (std::size_t i = 0; i < 5; ++i) {
    const KmallPing& ping = reader.pings()[i];
    const auto [lo, hi] = std::minmax_element(ping.sample_counts.begin(), ping.sample_counts.end());
    EXPECT_EQ(*lo, expected[i][0]) << "ping " << i;
    EXPECT_EQ(*hi, expected[i][1]) << "ping " << i;
    EXPECT_NEAR(ping.beam_angles_deg.front(), expected[i][2], 0.001);
    EXPECT_NEAR(ping.beam_angles_deg.back(), expected[i][3], 0.001);
    EXPECT_EQ(scans[i].height, expected[i][1]);
    // Column 0 is the last (starboard) beam; below its own samples the column is clear.
    const std::size_t own = ping.start_samples.back() + ping.sample_counts.back();
    for (std::size_t row = own; row < scans[i].height; ++row) {
      EXPECT_EQ(scans[i].pixels[row * scans[i].width], 0u) << "ping " << i << " row " << row;
    }
  }
}

TEST(Kmall, F32PixelsCarryTheSameIntensitiesAsU8) {
  ECHOSLICE_REQUIRE_SHARED_DATA(kEm2040 + ".kmall");
  const auto reader = open_or_die(shared_data_dir() / (kEm2040 + ".kmall"));
  auto u8 = reader.scan(2, {DbRange{-60.0, 20.0}, PixelFormat::U8});
  auto f32 = reader.scan(2, {DbRange{-60.0, 20.0}, PixelFormat::F32});
  ASSERT_TRUE(u8.ok() && f32.ok());
  ASSERT_EQ(f32->pixel_format, PixelFormat::F32);
  std::size_t lit = 0;
  for (std::uint32_t v = 0; v < u8->height; v += 7) {
    for (std::uint32_t u = 0; u < u8->width; u += 5) {
      EXPECT_NEAR(u8->intensity(u, v), f32->intensity(u, v), 0.5 / 255.0 + 1e-6);
      lit += f32->intensity(u, v) > 0.5f ? 1 : 0;
    }
  }
  EXPECT_GT(lit, 20u);  // the seabed echo
}

// Hand conversion of a GGA field: ddmm.mmmmm → degrees.
double gga_degrees(double ddmm, bool negative) {
  const double degrees = std::floor(ddmm / 100.0);
  const double value = degrees + (ddmm - 100.0 * degrees) / 60.0;
  return negative ? -value : value;
}

TEST(Kmall, VesselTrackFollowsTheSpoFixes) {
  ECHOSLICE_REQUIRE_SHARED_DATA(kEm2040 + ".kmall");
  const auto reader = open_or_die(shared_data_dir() / (kEm2040 + ".kmall"));
  // The .kmall holds two #SPO, the .kmwcd repeats the first: two distinct fixes. Their raw
  // sentences: $GPGGA,155614.056,2734.98010,N,08245.27049,W,... and
  //            $GPGGA,155614.256,2734.98001,N,08245.27029,W,...
  ASSERT_EQ(reader.positions().size(), 2u);
  const double lat0 = gga_degrees(2734.98010, false), lon0 = gga_degrees(8245.27049, true);
  const double lat1 = gga_degrees(2734.98001, false), lon1 = gga_degrees(8245.27029, true);
  EXPECT_NEAR(reader.positions()[0].latitude_deg, lat0, 1e-9);
  EXPECT_NEAR(reader.positions()[0].longitude_deg, lon0, 1e-9);
  EXPECT_NEAR(reader.positions()[1].latitude_deg, lat1, 1e-9);
  EXPECT_NEAR(reader.positions()[1].longitude_deg, lon1, 1e-9);
  // 15:56:14.056 UTC on 26 July 2024.
  EXPECT_NEAR(reader.positions()[0].time_s, 1722009374.056, 1e-3);
  EXPECT_EQ(reader.origin_latitude_deg(), reader.positions()[0].latitude_deg);

  // Expected east/north on a sphere of 6371 km (within 0.5 % of WGS84 here: ±2 mm over these
  // 0.4 m): linear between the fixes; before the first, dead reckoning with its speed and
  // course over ground (1.918 m/s, 115.8°).
  const double r = 6371000.0, rad = M_PI / 180.0;
  auto en = [&](double lat, double lon) {
    return glm::dvec2((lon - lon0) * rad * r * std::cos(lat0 * rad), (lat - lat0) * rad * r);
  };
  const KmallPosition& f0 = reader.positions()[0];
  const KmallPosition& f1 = reader.positions()[1];
  const glm::dvec2 e1 = en(lat1, lon1);
  for (const KmallPing& ping : reader.pings()) {
    glm::dvec2 expected;
    if (ping.time_s < f0.time_s) {
      expected = glm::dvec2(std::sin(f0.course_deg * rad), std::cos(f0.course_deg * rad)) *
                 (f0.speed_m_s * (ping.time_s - f0.time_s));
    } else {
      expected = e1 * ((ping.time_s - f0.time_s) / (f1.time_s - f0.time_s));
    }
    auto nav = reader.navigation(ping);
    ASSERT_TRUE(nav.ok());
    EXPECT_NEAR(nav->reference_enu_m.x, expected.x, 0.01) << "ping " << ping.ping_count;
    EXPECT_NEAR(nav->reference_enu_m.y, expected.y, 0.01) << "ping " << ping.ping_count;
    // The reference point: SWLZ = 0.330 m above the water line, heave a few cm.
    EXPECT_NEAR(nav->reference_enu_m.z, 0.33, 0.06);
    // The fan's apex is the #IIP lever arm TRAI_HD1 X=1.100 Y=0.020 Z=0.510 away.
    EXPECT_NEAR(glm::length(nav->transducer_enu_m - nav->reference_enu_m),
                std::sqrt(1.1 * 1.1 + 0.02 * 0.02 + 0.51 * 0.51), 1e-6);
  }
  // Scan poses: translation at the transducer; plane y (the fan's axis) points down.
  const std::vector<Scan> scans = all_scans(reader);
  ASSERT_EQ(scans.size(), 6u);
  auto first = reader.navigation(reader.pings().front());
  EXPECT_NEAR(scans[0].pose[3][0], first->transducer_enu_m.x, 1e-9);
  EXPECT_LT(scans[0].pose[1][2], -0.99);
  // The vessel moved about 1.9 m/s × 0.208 s between the first and last ping.
  const glm::dvec3 moved = glm::dvec3(scans[5].pose[3]) - glm::dvec3(scans[0].pose[3]);
  EXPECT_NEAR(glm::length(glm::dvec2(moved)), 0.39, 0.05);
}

std::vector<std::size_t> datagram_offsets(const std::string& bytes, const std::string& type) {
  std::vector<std::size_t> out;
  for (std::size_t o = 0; o + 8 <= bytes.size();) {
    std::uint32_t size;
    std::memcpy(&size, bytes.data() + o, 4);
    if (bytes.compare(o + 4, 4, type) == 0) out.push_back(o);
    o += size;
  }
  return out;
}

// One #MWC's beams as EMdgmFormat.h (Rev I) lays them out, read here apart from the reader:
// the rx info's sample rate and sound speed, and per beam its angle, detected range (samples
// from the transducer; 0: none) and amplitudes (int8, 0.5 dB) from its start sample.
struct MwcBeams {
  double sample_rate_hz = 0.0, sound_speed_m_s = 0.0;
  std::vector<float> angles_deg;
  std::vector<std::uint16_t> start, detected;
  std::vector<float> detected_fine;  // detectedRangeInSamplesHighResolution; NaN: none
  std::vector<std::vector<std::int8_t>> amplitudes;
};

MwcBeams mwc_beams(const std::string& bytes, std::size_t datagram) {
  const auto u8 = [&](std::size_t o) { return static_cast<std::uint8_t>(bytes[o]); };
  const auto u16 = [&](std::size_t o) {
    std::uint16_t v;
    std::memcpy(&v, bytes.data() + o, 2);
    return v;
  };
  const auto f32 = [&](std::size_t o) {
    float v;
    std::memcpy(&v, bytes.data() + o, 4);
    return v;
  };
  MwcBeams out;
  std::size_t o = datagram + 20 + 4;  // the header, the partition
  o += u16(o);                        // numBytesCmnPart
  const std::size_t tx = o;           // numBytesTxInfo, numTxSectors, numBytesPerTxSector
  o += u16(tx) + std::size_t{u16(tx + 2)} * u16(tx + 4);
  const std::size_t rx = o;
  const std::uint16_t beams = u16(rx + 2);
  const std::uint8_t entry_bytes = u8(rx + 4);
  const std::uint8_t phase_flag = u8(rx + 5);
  out.sample_rate_hz = f32(rx + 8);
  out.sound_speed_m_s = f32(rx + 12);
  o += u16(rx);  // numBytesRxInfo
  for (std::uint16_t b = 0; b < beams; ++b) {
    out.angles_deg.push_back(f32(o));
    out.start.push_back(u16(o + 4));
    out.detected.push_back(u16(o + 6));
    out.detected_fine.push_back(entry_bytes >= 16 ? f32(o + 12)
                                                  : std::numeric_limits<float>::quiet_NaN());
    const std::uint16_t samples = u16(o + 10);
    o += entry_bytes;
    std::vector<std::int8_t> amplitudes(samples);
    std::memcpy(amplitudes.data(), bytes.data() + o, samples);
    out.amplitudes.push_back(std::move(amplitudes));
    o += std::size_t{samples} * (1 + (phase_flag == 1 ? 1 : phase_flag == 2 ? 2 : 0));
  }
  return out;
}

// The sounder's bottom per beam reaches each scan's columns (by increasing angle toward
// starboard) as a range c / (2 fs) per sample, at the centre of the detected sample as rows
// are drawn (n + ½, n to a fraction of a sample where the entry holds the high-resolution
// detection, whose floor is the whole one), NaN where it detected none; most beams have
// one, and it is where the water column's echo is: the strongest sample within 5 samples of it
// stands 20 dB above the beam's median (the seabed is the strongest echo of these pings).
TEST(Kmall, TheSoundersBottomDetectionReachesEachColumnWhereTheEchoIs) {
  for (const std::string& recording : {kEm2040, kEm2042}) {
    SCOPED_TRACE(recording);
    ECHOSLICE_REQUIRE_SHARED_DATA(recording + ".kmall");
    const auto reader = open_or_die(shared_data_dir() / (recording + ".kmall"));
    const std::vector<Scan> scans = all_scans(reader);
    const std::string kmwcd = read_file(shared_data_dir() / (recording + ".kmwcd"));
    const std::vector<std::size_t> datagrams = datagram_offsets(kmwcd, "#MWC");
    ASSERT_EQ(datagrams.size(), scans.size());
    std::size_t detected = 0, beams = 0, at_the_echo = 0;
    for (std::size_t i = 0; i < scans.size(); ++i) {
      const MwcBeams mwc = mwc_beams(kmwcd, datagrams[i]);
      const Scan& scan = scans[i];
      ASSERT_EQ(scan.bottom_range_m.size(), mwc.angles_deg.size());
      std::vector<std::size_t> by_angle(mwc.angles_deg.size());
      std::iota(by_angle.begin(), by_angle.end(), 0);
      std::stable_sort(by_angle.begin(), by_angle.end(), [&](std::size_t a, std::size_t b) {
        return mwc.angles_deg[a] > mwc.angles_deg[b];  // +: port; columns from port, φ = −angle
      });
      const double sample_m = mwc.sound_speed_m_s / (2.0 * mwc.sample_rate_hz);
      for (std::size_t c = 0; c < by_angle.size(); ++c) {
        const std::size_t beam = by_angle[c];
        ++beams;
        if (mwc.detected[beam] == 0) {
          EXPECT_TRUE(std::isnan(scan.bottom_range_m[c])) << "ping " << i << " column " << c;
          continue;
        }
        ++detected;
        const float fine = mwc.detected_fine[beam];
        ASSERT_FALSE(std::isnan(fine)) << "these files' #MWC entries are 16 bytes";
        ASSERT_EQ(std::floor(fine), mwc.detected[beam]) << "ping " << i << " beam " << beam;
        EXPECT_NEAR(scan.bottom_range_m[c], (fine + 0.5) * sample_m, 1e-4)
            << "ping " << i << " column " << c;
        const std::vector<std::int8_t>& a = mwc.amplitudes[beam];
        if (a.empty()) continue;
        std::vector<std::int8_t> sorted = a;
        std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
        const int median = sorted[sorted.size() / 2];
        const long at = static_cast<long>(mwc.detected[beam]) - mwc.start[beam];
        int strongest = -128;
        for (long s = std::max(0L, at - 5); s <= std::min<long>(at + 5, a.size() - 1); ++s) {
          strongest = std::max<int>(strongest, a[s]);
        }
        at_the_echo += (strongest - median) * 0.5 >= 20.0;
      }
    }
    std::fprintf(stderr, "%s: %zu of %zu beams detected, %zu of them at an echo 20 dB up\n",
                 recording.c_str(), detected, beams, at_the_echo);
    EXPECT_GE(detected, beams * 90 / 100);  // EM2040: 1423 of 1536, EM2042: 1279 of 1280
    EXPECT_GE(at_the_echo, detected * 95 / 100);
  }
}

TEST(Kmall, TruncatedWaterColumnFileNamesByteAndDatagramAndKeepsThePingsBefore) {
  ECHOSLICE_REQUIRE_SHARED_DATA(kEm2040 + ".kmall");
  TempDir dir;
  std::string kmwcd = read_file(shared_data_dir() / (kEm2040 + ".kmwcd"));
  const std::size_t fifth = datagram_offsets(kmwcd, "#MWC").at(4);
  kmwcd.resize(fifth + 1000);
  write_file(dir / "cut.kmwcd", kmwcd);
  write_file(dir / "cut.kmall", read_file(shared_data_dir() / (kEm2040 + ".kmall")));
  const auto reader = open_or_die(dir / "cut.kmall");
  ASSERT_EQ(reader.pings().size(), 4u);
  ASSERT_EQ(reader.problems().size(), 1u);
  EXPECT_THAT(reader.problems()[0],
              HasSubstr("cut.kmwcd: truncated at byte " + std::to_string(fifth + 1000) +
                        ": datagram #MWC at byte " + std::to_string(fifth) +
                        " needs 100948 bytes, the file holds 1000 of them"));
  SurveyReadReport report;
  const std::vector<Scan> scans = all_scans(reader, &report);
  EXPECT_EQ(report.accepted, 4u);
  EXPECT_EQ(report.skipped, 1u);
  ASSERT_EQ(scans.size(), 4u);
  EXPECT_EQ(scans[3].sequence, 64050u);
}

TEST(Kmall, TruncatedKmallKeepsTheSensorDataBeforeTheCut) {
  ECHOSLICE_REQUIRE_SHARED_DATA(kEm2040 + ".kmall");
  TempDir dir;
  std::string kmall = read_file(shared_data_dir() / (kEm2040 + ".kmall"));
  const std::size_t second_spo = datagram_offsets(kmall, "#SPO").at(1);
  kmall.resize(second_spo + 30);
  write_file(dir / "cut.kmall", kmall);
  write_file(dir / "cut.kmwcd", read_file(shared_data_dir() / (kEm2040 + ".kmwcd")));
  const auto reader = open_or_die(dir / "cut.kmall");
  EXPECT_EQ(reader.pings().size(), 6u);      // in the whole .kmwcd
  EXPECT_EQ(reader.positions().size(), 1u);  // the second fix was cut off
  ASSERT_EQ(reader.problems().size(), 1u);
  EXPECT_THAT(reader.problems()[0],
              HasSubstr("cut.kmall: truncated at byte " + std::to_string(second_spo + 30) +
                        ": datagram #SPO at byte " + std::to_string(second_spo)));
}

TEST(Kmall, UnknownDatagramTypesAndNewerVersionsAreSkippedAndCounted) {
  ECHOSLICE_REQUIRE_SHARED_DATA(kEm2040 + ".kmall");
  TempDir dir;
  std::string kmwcd = read_file(shared_data_dir() / (kEm2040 + ".kmwcd"));
  // A #MWC of a version this reader does not know, and a datagram type nobody knows.
  kmwcd[datagram_offsets(kmwcd, "#MWC").at(0) + 8] = 9;
  std::string unknown(32, '\0');
  const std::uint32_t size = 32;
  std::memcpy(unknown.data(), &size, 4);
  std::memcpy(unknown.data() + 4, "#ZZZ", 4);
  std::memcpy(unknown.data() + 28, &size, 4);
  kmwcd.insert(0, unknown);
  write_file(dir / "edited.kmwcd", kmwcd);
  write_file(dir / "edited.kmall", read_file(shared_data_dir() / (kEm2040 + ".kmall")));
  const auto reader = open_or_die(dir / "edited.kmall");
  EXPECT_EQ(reader.pings().size(), 5u);
  EXPECT_EQ(reader.ignored().at("#ZZZ"), 1u);
  EXPECT_EQ(reader.unknown().at("#MWC v9"), 1u);
  SurveyReadReport report;
  all_scans(reader, &report);
  EXPECT_EQ(report.accepted, 5u);
  EXPECT_EQ(report.skipped, 1u);
  EXPECT_THAT(report.warnings, ::testing::Contains(HasSubstr("1 datagram #MWC v9 skipped")));
}

TEST(Kmall, NoWaterColumnIsAnError) {
  TempDir dir;
  write_file(dir / "empty.kmall", "");
  auto reader = KmallReader::open(dir / "empty.kmall");
  ASSERT_FALSE(reader.ok());
  EXPECT_THAT(reader.error().message, HasSubstr("no water-column ping (#MWC)"));
  auto missing = KmallReader::open(dir / "none.kmall");
  ASSERT_FALSE(missing.ok());
  EXPECT_THAT(missing.error().message, HasSubstr("none.kmall: no such file"));
}

}  // namespace
}  // namespace echoslice::io
