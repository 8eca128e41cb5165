# filter: speckle reduction of scans before they reach the store (lowest-variance streamline
# filtering, Paper E) and the classic filters it is compared with. No GL; depends on io only.
add_library(echoslice_filter
  src/float_image.cpp
  src/streamline_filter.cpp
  src/reference_filter.cpp
  src/comparison_filters.cpp
  src/speckle_phantom.cpp
  src/filter_stage.cpp
  src/streamline_filter_3d.cpp
  src/reference_filter_3d.cpp
  src/scan_stack.cpp
)
add_library(echoslice::filter ALIAS echoslice_filter)
target_include_directories(echoslice_filter PUBLIC include PRIVATE src)
target_link_libraries(echoslice_filter PUBLIC echoslice::io_core PRIVATE fmt::fmt Threads::Threads)
# The row loops of the direction search are written for the auto-vectoriser. -O2 in GCC 12
# vectorises only with the "very cheap" cost model, which skips them; -O3 vectorises them but
# also jams the tap loop into the row loop, which runs scalar (stage 1: 12.9 ms against 4.9 ms
# per 434 × 343 scan, one core).
# (GCC's options; clang, which builds the fuzzers, vectorises at -O2 by itself.)
target_compile_options(echoslice_filter PRIVATE -O2
  "$<$<CXX_COMPILER_ID:GNU>:-ftree-vectorize;-fvect-cost-model=dynamic>")
echoslice_target_defaults(echoslice_filter)
