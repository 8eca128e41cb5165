#pragma once
// What every recording reader does with a scan it has decoded: validate it, apply the
// timestamp policy, count it, and hand it on.

#include <functional>
#include <string>

#include "echoslice/io/core/scan_validator.hpp"
#include "echoslice/io/core/timestamp_order.hpp"
#include "echoslice/io/survey/survey_reader.hpp"

namespace echoslice::io::detail {

// `where` names the scan in messages ("file.mha: frame 12").
void admit_scan(Scan&& scan, const std::string& where, TimestampOrder& order,
                const ValidationLimits& limits, SurveyReadReport& report,
                const std::function<void(Scan&&)>& on_scan);

// Parses a finite floating-point number that fills all of `text` (surrounding blanks allowed).
std::optional<double> parse_double(std::string_view text);

}  // namespace echoslice::io::detail
