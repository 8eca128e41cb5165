#include "echoslice/reconstruction/store_admission.hpp"

#include <fmt/format.h>

namespace echoslice::reconstruction {

io::Status admissible(const io::Scan& scan, std::uint32_t largest_side,
                      const std::optional<NewestScan>& newest) {
  if (scan.width > largest_side || scan.height > largest_side) {
    return io::Error{
        fmt::format("scan {}: {}×{} pixels exceed this OpenGL's largest 3D texture side, {} "
                    "(GL_MAX_3D_TEXTURE_SIZE); not rendered",
                    scan.sequence, scan.width, scan.height, largest_side)};
  }
  // Each stream's own order is its source's business (io::TimestampOrder); this is the last
  // line for scans from several sources, or a sender whose clock stepped back.
  if (newest && !(scan.timestamp_s > newest->timestamp_s)) {
    return io::Error{fmt::format(
        "scan {}: timestamp {} s is not later than {} s of the newest stored scan {} (scans "
        "enter the store in time order); not stored",
        scan.sequence, scan.timestamp_s, newest->timestamp_s, newest->sequence)};
  }
  return io::Success{};
}

io::Status StoreAdmission::admit(const io::Scan& scan) {
  io::Status status = admissible(scan, largest_side_, newest_);
  if (status) newest_ = NewestScan{scan.sequence, scan.timestamp_s};
  return status;
}

}  // namespace echoslice::reconstruction
