#include "echoslice/io/core/scan_metadata.hpp"

namespace echoslice::io {

const char* to_string(Modality modality) {
  switch (modality) {
    case Modality::Unknown:
      return "unknown";
    case Modality::Sonar:
      return "sonar";
    case Modality::Ultrasound:
      return "ultrasound";
    case Modality::Other:
      return "other";
  }
  return "unknown";
}

std::optional<Modality> parse_modality(std::string_view text) {
  for (const Modality m :
       {Modality::Unknown, Modality::Sonar, Modality::Ultrasound, Modality::Other}) {
    if (text == to_string(m)) return m;
  }
  return std::nullopt;
}

const char* to_string(DbQuantity quantity) {
  switch (quantity) {
    case DbQuantity::Amplitude:
      return "amplitude";
    case DbQuantity::Sv:
      return "Sv";
    case DbQuantity::Ts:
      return "TS";
  }
  return "amplitude";
}

std::optional<DbQuantity> parse_db_quantity(std::string_view text) {
  for (const DbQuantity q : {DbQuantity::Amplitude, DbQuantity::Sv, DbQuantity::Ts}) {
    if (text == to_string(q)) return q;
  }
  return std::nullopt;
}

}  // namespace echoslice::io
