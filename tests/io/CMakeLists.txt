# GPU-free tests of the io module.
add_executable(echoslice_io_tests
  scan_queue_test.cpp
  scan_validator_test.cpp
  timestamp_order_test.cpp
  scan_geometry_test.cpp
  survey_summary_test.cpp
  bitmap_pixel_types_test.cpp
  survey_round_trip_test.cpp
  partial_failure_test.cpp
  synthetic_survey_test.cpp
  plus_sequence_test.cpp
  kmall_reader_test.cpp
  wire_protocol_test.cpp
  wire_conformance_test.cpp
  tcp_scan_server_test.cpp
  tcp_server_limits_test.cpp
  tcp_scan_client_test.cpp
  replay_source_test.cpp
  watched_directory_source_test.cpp
  igtl_client_test.cpp
  udp_scan_receiver_test.cpp
  udp_reassembly_test.cpp
  usb_scan_source_test.cpp
)
target_include_directories(echoslice_io_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../support)
target_link_libraries(echoslice_io_tests PRIVATE
  echoslice::io PkgConfig::OpenImageIO ZLIB::ZLIB fmt::fmt Boost::headers Threads::Threads OpenIGTLink::OpenIGTLink GTest::gmock GTest::gtest_main)
# The real recordings beside the repository (../shared/data).
target_compile_definitions(echoslice_io_tests PRIVATE
  ECHOSLICE_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data")
echoslice_target_defaults(echoslice_io_tests)
gtest_discover_tests(echoslice_io_tests DISCOVERY_TIMEOUT 60)
