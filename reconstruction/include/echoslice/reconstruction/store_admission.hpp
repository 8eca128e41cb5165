#pragma once
// Which scans the store takes, stated once: a scan no side of which is longer than the GL's
// largest 3D texture side, and whose timestamp is later than the newest stored scan's (the
// store is a time-ordered queue; pairing joins each scan to the one before it). The renderer
// checks it against its store; StoreAdmission applies it ahead of the store, in arrival
// order, where a pipeline must know which scans the store will keep before it sees them.

#include <cstdint>
#include <optional>

#include "echoslice/io/core/result.hpp"
#include "echoslice/io/core/scan.hpp"

namespace echoslice::reconstruction {

struct NewestScan {
  std::uint64_t sequence = 0;
  double timestamp_s = 0.0;
};

// Success, or why `scan` cannot follow `newest` (none: an empty store) into a store whose
// texture sides are at most `largest_side` texels.
io::Status admissible(const io::Scan& scan, std::uint32_t largest_side,
                      const std::optional<NewestScan>& newest);

class StoreAdmission {
 public:
  explicit StoreAdmission(std::uint32_t largest_side) : largest_side_(largest_side) {}
  // Success makes `scan` the newest: every later scan is judged against it.
  io::Status admit(const io::Scan& scan);

 private:
  std::uint32_t largest_side_;
  std::optional<NewestScan> newest_;
};

}  // namespace echoslice::reconstruction
