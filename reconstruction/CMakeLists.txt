# reconstruction: scan store bookkeeping, pairing, hexahedra, slicing geometry. GL-free;
# depends on io only.
add_library(echoslice_reconstruction
  src/scan_store.cpp
  src/scan_pairing.cpp
  src/hexahedron.cpp
  src/plane_slicing.cpp
  src/store_admission.cpp
  src/intensity_summary.cpp
  src/near_field.cpp
  src/bottom_detection.cpp
  src/seabed.cpp
  src/school_detection.cpp
)
add_library(echoslice::reconstruction ALIAS echoslice_reconstruction)
target_include_directories(echoslice_reconstruction PUBLIC include PRIVATE src)
target_link_libraries(echoslice_reconstruction PUBLIC echoslice::io_core glm::glm PRIVATE fmt::fmt)
echoslice_target_defaults(echoslice_reconstruction)
# The intensity ranges and near-field bands of every arriving scan (passes over its pixels,
# on the render thread): GCC 12's -O2 "very cheap" cost model leaves those loops scalar.
# (GCC's options; clang, which builds the fuzzers, vectorises these at -O2 by itself.)
set_source_files_properties(src/scan_store.cpp src/intensity_summary.cpp src/near_field.cpp
  PROPERTIES
  COMPILE_OPTIONS "$<$<CXX_COMPILER_ID:GNU>:-ftree-vectorize;-fvect-cost-model=dynamic>")
