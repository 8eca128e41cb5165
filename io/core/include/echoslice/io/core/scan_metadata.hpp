#pragma once
// What a scan stream is and what its intensities mean: the metadata block that survey
// headers, the wire protocol and the recording readers carry (docs/formats.md,
// docs/protocol.md). Every default a frame is rendered with — transfer function, shadows,
// camera, outlines — is decided from it (render/core view_defaults.hpp).

#include <cstdint>
#include <optional>
#include <string_view>

namespace echoslice::io {

enum class Modality : std::uint8_t {
  Unknown = 0,  // nothing said: defaults as for sonar, the original use
  Sonar = 1,
  Ultrasound = 2,
  Other = 3,
};

// What a sonar's dB values are: volume backscattering strength, target strength, or an
// uncalibrated amplitude (Kongsberg water column with TVG applied).
enum class DbQuantity : std::uint8_t {
  Amplitude = 0,
  Sv = 1,
  Ts = 2,
};

// Intensities in [0, 1] are linear in dB between these: 0 ↔ at_zero_db, 1 ↔ at_one_db.
struct DbScale {
  DbQuantity quantity = DbQuantity::Amplitude;
  double at_zero_db = 0.0;
  double at_one_db = 1.0;

  double db(double intensity) const { return at_zero_db + intensity * (at_one_db - at_zero_db); }
  bool operator==(const DbScale&) const = default;
};

struct ScanMetadata {
  Modality modality = Modality::Unknown;
  std::optional<DbScale> db;  // none: intensities without a unit

  bool operator==(const ScanMetadata&) const = default;
};

// "unknown", "sonar", "ultrasound", "other"; parse returns none for anything else.
const char* to_string(Modality modality);
std::optional<Modality> parse_modality(std::string_view text);
// "amplitude", "Sv", "TS" (the names acousticians write); parse is case-sensitive.
const char* to_string(DbQuantity quantity);
std::optional<DbQuantity> parse_db_quantity(std::string_view text);

}  // namespace echoslice::io
