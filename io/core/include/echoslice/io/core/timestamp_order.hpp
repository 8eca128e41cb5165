#pragma once
// The policy for non-monotonic timestamps within one stream.
//
// The store is a time-ordered queue and pairing joins each scan to the one before it, so a
// stream's scans must arrive with strictly increasing timestamps. A scan whose timestamp is
// not later than the newest accepted one (a duplicate, a clock step backwards, a late
// packet) is rejected and counted; the stream goes on with the next scan. Recorded surveys
// are read in file-number order and get the same policy. Reordering is deliberately not
// attempted: a live renderer cannot wait for stragglers.

#include <cstdint>
#include <optional>
#include <string>

#include "echoslice/io/core/result.hpp"

namespace echoslice::io {

class TimestampOrder {
 public:
  // Accepts `timestamp_s` if it is later than every accepted one; otherwise an Error naming
  // both timestamps and the sequence numbers.
  Status admit(std::uint64_t sequence, double timestamp_s);

  std::optional<double> newest_timestamp_s() const { return newest_timestamp_s_; }
  std::uint64_t rejected_count() const { return rejected_count_; }

 private:
  std::optional<double> newest_timestamp_s_;
  std::uint64_t newest_sequence_ = 0;
  std::uint64_t rejected_count_ = 0;
};

}  // namespace echoslice::io
