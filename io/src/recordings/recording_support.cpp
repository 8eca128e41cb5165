#include "recording_support.hpp"

#include <cmath>
#include <cstdlib>

#include <fmt/format.h>

namespace echoslice::io::detail {

void admit_scan(Scan&& scan, const std::string& where, TimestampOrder& order,
                const ValidationLimits& limits, SurveyReadReport& report,
                const std::function<void(Scan&&)>& on_scan) {
  const std::vector<ScanProblem> problems = validate_scan(scan, limits);
  if (!problems.empty()) {
    for (const ScanProblem& problem : problems) {
      report.problems.push_back(fmt::format("{}: {}", where, problem.message));
    }
    ++report.skipped;
    return;
  }
  if (Status admitted = order.admit(scan.sequence, scan.timestamp_s); !admitted) {
    report.problems.push_back(fmt::format("{}: {}", where, admitted.error().message));
    ++report.skipped;
    return;
  }
  ++report.accepted;
  on_scan(std::move(scan));
}

std::optional<double> parse_double(std::string_view text) {
  while (!text.empty() && std::isspace(static_cast<unsigned char>(text.front()))) {
    text.remove_prefix(1);
  }
  while (!text.empty() && std::isspace(static_cast<unsigned char>(text.back()))) {
    text.remove_suffix(1);
  }
  if (text.empty()) return std::nullopt;
  const std::string copy(text);
  char* end = nullptr;
  const double value = std::strtod(copy.c_str(), &end);
  if (end != copy.c_str() + copy.size() || !std::isfinite(value)) return std::nullopt;
  return value;
}

}  // namespace echoslice::io::detail
