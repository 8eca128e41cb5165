add_executable(echoslice_io_tests
  scan_validator_test.cpp
)
target_link_libraries(echoslice_io_tests PRIVATE echoslice::io GTest::gtest_main)
echoslice_target_defaults(echoslice_io_tests)
gtest_discover_tests(echoslice_io_tests DISCOVERY_TIMEOUT 60
  PROPERTIES ENVIRONMENT "ECHOSLICE_SHARED_DIR=${CMAKE_SOURCE_DIR}/../shared")
