# GPU-free tests of the reconstruction module.
add_executable(echoslice_reconstruction_tests
  scan_store_test.cpp
  scan_pairing_test.cpp
  hexahedron_test.cpp
  plane_slicing_test.cpp
  store_admission_test.cpp
  intensity_summary_test.cpp
  near_field_test.cpp
  bottom_detection_test.cpp
  school_detection_test.cpp
)
target_include_directories(echoslice_reconstruction_tests PRIVATE
  ${CMAKE_CURRENT_SOURCE_DIR}/../support)
target_link_libraries(echoslice_reconstruction_tests PRIVATE
  echoslice::reconstruction echoslice::io tomlplusplus::tomlplusplus GTest::gmock
  GTest::gtest_main)
# The real sweeps beside the repository (../shared/data).
target_compile_definitions(echoslice_reconstruction_tests PRIVATE
  ECHOSLICE_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data")
echoslice_target_defaults(echoslice_reconstruction_tests)
gtest_discover_tests(echoslice_reconstruction_tests DISCOVERY_TIMEOUT 60)
