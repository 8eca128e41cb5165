# GPU-free tests of the filter module.
add_executable(echoslice_filter_tests
  streamline_filter_test.cpp
  comparison_filters_test.cpp
  filter_stage_test.cpp
  streamline_filter_3d_test.cpp
)
target_include_directories(echoslice_filter_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../support)
target_link_libraries(echoslice_filter_tests PRIVATE
  echoslice::filter GTest::gmock GTest::gtest_main)
echoslice_target_defaults(echoslice_filter_tests)
gtest_discover_tests(echoslice_filter_tests DISCOVERY_TIMEOUT 60)
