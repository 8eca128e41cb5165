#pragma once
// Kongsberg KMALL recordings: water-column pings (#MWC, usually in the .kmwcd beside the
// .kmall), positions (#SPO), attitude (#SKM) and installation parameters (#IIP), read from the
// published datagram format (EMdgmFormat.h, revisions F–I) by each datagram's own size fields
// (docs/formats.md, "Kongsberg KMALL").

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <stop_token>
#include <string>
#include <vector>

#include <glm/vec3.hpp>

#include "echoslice/io/core/pixel_format.hpp"
#include "echoslice/io/core/result.hpp"
#include "echoslice/io/core/scan.hpp"
#include "echoslice/io/core/scan_validator.hpp"
#include "echoslice/io/recordings/sonar_amplitude.hpp"
#include "echoslice/io/survey/survey_reader.hpp"

namespace echoslice::io {

struct KmallOptions {
  DbRange db_range;
  PixelFormat pixel_format = PixelFormat::U8;  // u8 or f32 intensities
};

// What every scan of a KMALL recording is: sonar, its intensities uncalibrated amplitudes
// (TVG applied) in dB, linear between the options' db_range (docs/formats.md).
ScanMetadata kmall_scan_metadata(const KmallOptions& options);

// One #SPO fix (corrected position of the vessel reference point).
struct KmallPosition {
  double time_s = 0.0;  // the sensor's time of the fix (UTC seconds since 1970)
  double latitude_deg = 0.0;
  double longitude_deg = 0.0;
  double speed_m_s = -1.0;   // −1: unavailable
  double course_deg = -4.0;  // −4: unavailable
};

// One #SKM (KM binary) attitude sample.
struct KmallAttitude {
  double time_s = 0.0;
  double roll_deg = 0.0;     // + starboard down
  double pitch_deg = 0.0;    // + bow up
  double heading_deg = 0.0;  // true north, clockwise
  double heave_m = 0.0;      // + down
};

// Installation parameters from #IIP (vessel coordinates: x forward, y starboard, z down).
struct KmallInstallation {
  std::string text;                                 // as recorded
  std::map<std::string, glm::dvec3> transducers_m;  // TRAI_HD1, TRAI_RX1, ... → X, Y, Z
  double water_line_z_m = 0.0;                      // EMXI SWLZ: water line below the ref. point
};

// One water-column ping as recorded (amplitudes are read when the scan is built).
struct KmallPing {
  std::filesystem::path file;
  std::uint64_t offset = 0;  // byte offset of the datagram
  std::uint32_t size = 0;
  double time_s = 0.0;  // midpoint of the first transmitted pulse
  std::uint16_t ping_count = 0;
  std::uint8_t rx_fans = 1;
  std::uint8_t rx_fan_index = 0;
  std::uint8_t rx_transducer_index = 0;
  double heave_m = 0.0;  // from the ping's own #MWC tx info
  double sample_rate_hz = 0.0;
  double sound_speed_m_s = 0.0;
  std::uint8_t phase_flag = 0;
  std::vector<float> beam_angles_deg;  // re vertical, + toward port, as recorded
  std::vector<std::uint16_t> start_samples;
  std::vector<std::uint16_t> sample_counts;
  // The sounder's bottom detection per beam, in samples from the transducer (the numbering
  // of start_samples); 0: none in that beam. detectedRangeInSamples is the whole sample;
  // from #MWC version 1 on (beam entries of 16 bytes) the entry also carries the detection
  // to a fraction of a sample, which this holds then (the whole one is its floor).
  std::vector<float> detected_samples;
};

// Where the vessel and the transducer were at a ping, in the local east-north-up frame.
struct KmallNavigation {
  glm::dvec3 reference_enu_m{0.0};   // vessel reference point
  glm::dvec3 transducer_enu_m{0.0};  // the receiving transducer (the fan's apex)
  double roll_deg = 0.0;
  double pitch_deg = 0.0;
  double heading_deg = 0.0;
  double heave_m = 0.0;
  double position_extrapolated_s = 0.0;  // how far outside the #SPO fixes' time span
};

class KmallReader {
 public:
  // Opens a .kmall (and the .kmwcd beside it, if any) or a .kmwcd (and its .kmall). Indexes
  // every datagram by its size fields; a cut-off file is reported in problems() and what came
  // before the cut is kept. Fails only when no file is readable or no water column is found.
  static Result<KmallReader> open(const std::filesystem::path& file);

  const std::vector<std::filesystem::path>& files() const { return files_; }
  const std::vector<KmallPing>& pings() const { return pings_; }
  const std::vector<KmallPosition>& positions() const { return positions_; }
  const std::vector<KmallAttitude>& attitudes() const { return attitudes_; }
  const KmallInstallation& installation() const { return installation_; }
  const std::vector<std::string>& problems() const { return problems_; }
  const std::vector<std::string>& warnings() const { return warnings_; }
  // Datagrams not used, by type and version ("#MRZ v3"), and those skipped as unknown.
  const std::map<std::string, std::size_t>& ignored() const { return ignored_; }
  const std::map<std::string, std::size_t>& unknown() const { return unknown_; }
  std::size_t skipped_pings() const { return skipped_pings_; }

  double origin_latitude_deg() const { return origin_lat_deg_; }
  double origin_longitude_deg() const { return origin_lon_deg_; }
  // Local tangent plane at the first fix (docs/formats.md): metres east and north.
  glm::dvec2 east_north_m(double latitude_deg, double longitude_deg) const;

  Result<KmallNavigation> navigation(const KmallPing& ping) const;
  Result<Scan> scan(std::size_t ping_index, const KmallOptions& options = {}) const;

  // Every ping through validation and the TimestampOrder policy, in file order; `stop` ends
  // the pass before the next ping.
  SurveyReadReport read(const KmallOptions& options, const std::function<void(Scan&&)>& on_scan,
                        const std::function<void(std::size_t)>& on_progress = {},
                        const ValidationLimits& limits = {}, std::stop_token stop = {}) const;

 private:
  void index_file(const std::filesystem::path& file);

  std::vector<std::filesystem::path> files_;
  std::vector<KmallPing> pings_;
  std::vector<std::uint64_t> sequences_;  // ping counters unwrapped
  std::vector<KmallPosition> positions_;
  std::vector<glm::dvec2> positions_en_m_;
  std::vector<KmallAttitude> attitudes_;
  KmallInstallation installation_;
  bool have_installation_ = false;
  std::vector<std::string> problems_;
  std::vector<std::string> warnings_;
  std::map<std::string, std::size_t> ignored_;
  std::map<std::string, std::size_t> unknown_;
  std::size_t skipped_pings_ = 0;
  double origin_lat_deg_ = 0.0;
  double origin_lon_deg_ = 0.0;
};

}  // namespace echoslice::io
