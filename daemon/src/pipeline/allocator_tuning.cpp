#include "echoslice/daemon/pipeline/allocator_tuning.hpp"

#include <malloc.h>

namespace echoslice::daemon {

void keep_scan_buffers_mapped() {
  mallopt(M_MMAP_THRESHOLD, 64 << 20);
  mallopt(M_TRIM_THRESHOLD, 512 << 20);
}

}  // namespace echoslice::daemon
