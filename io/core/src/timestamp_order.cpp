#include "echoslice/io/core/timestamp_order.hpp"

#include <fmt/format.h>

namespace echoslice::io {

Status TimestampOrder::admit(std::uint64_t sequence, double timestamp_s) {
  if (newest_timestamp_s_ && !(timestamp_s > *newest_timestamp_s_)) {
    ++rejected_count_;
    return Error{fmt::format(
        "timestamp {} s of scan {} is not later than {} s of the newest accepted scan {} "
        "(timestamps must increase within a stream)",
        timestamp_s, sequence, *newest_timestamp_s_, newest_sequence_)};
  }
  newest_timestamp_s_ = timestamp_s;
  newest_sequence_ = sequence;
  return Success{};
}

}  // namespace echoslice::io
