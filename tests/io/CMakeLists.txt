# GPU-free tests of io, one folder per folder of io. The core's tests link the core alone.
add_executable(echoslice_io_core_tests
  core/scan_queue_test.cpp
  core/scan_validator_test.cpp
  core/timestamp_order_test.cpp
  core/scan_geometry_test.cpp
  core/little_endian_test.cpp
  core/image_metrics_test.cpp
)
target_include_directories(echoslice_io_core_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../support)
target_link_libraries(echoslice_io_core_tests PRIVATE echoslice::io_core GTest::gmock GTest::gtest_main)
echoslice_target_defaults(echoslice_io_core_tests)
gtest_discover_tests(echoslice_io_core_tests DISCOVERY_TIMEOUT 60)

# Survey directories, recordings, synthetic surveys: files only.
add_executable(echoslice_io_tests
  survey/survey_summary_test.cpp
  survey/bitmap_pixel_types_test.cpp
  survey/survey_round_trip_test.cpp
  survey/partial_failure_test.cpp
  survey/survey_metadata_test.cpp
  synthetic/synthetic_survey_test.cpp
  recordings/plus_sequence_test.cpp
  recordings/kmall_reader_test.cpp
  recordings/recording_metadata_test.cpp
)
target_include_directories(echoslice_io_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../support)
target_link_libraries(echoslice_io_tests PRIVATE
  echoslice::io PkgConfig::OpenImageIO ZLIB::ZLIB fmt::fmt tomlplusplus::tomlplusplus
  GTest::gmock GTest::gtest_main)
# The real recordings beside the repository (../shared/data).
target_compile_definitions(echoslice_io_tests PRIVATE
  ECHOSLICE_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data")
echoslice_target_defaults(echoslice_io_tests)
gtest_discover_tests(echoslice_io_tests DISCOVERY_TIMEOUT 60)

# The wire protocol and the live sources, on real sockets on loopback.
add_executable(echoslice_io_stream_tests
  wire/wire_protocol_test.cpp
  wire/wire_conformance_test.cpp
  wire/wire_metadata_conformance_test.cpp
  wire/udp_reassembly_test.cpp
  sources/tcp_scan_server_test.cpp
  sources/tcp_server_limits_test.cpp
  sources/tcp_scan_client_test.cpp
  sources/replay_source_test.cpp
  sources/watched_directory_source_test.cpp
  sources/igtl_client_test.cpp
  sources/udp_scan_receiver_test.cpp
  sources/usb_scan_source_test.cpp
  sources/source_thread_test.cpp
)
target_include_directories(echoslice_io_stream_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../support)
target_link_libraries(echoslice_io_stream_tests PRIVATE
  echoslice::io PkgConfig::OpenImageIO ZLIB::ZLIB fmt::fmt Boost::headers Threads::Threads
  OpenIGTLink::OpenIGTLink GTest::gmock GTest::gtest_main)
target_compile_definitions(echoslice_io_stream_tests PRIVATE
  ECHOSLICE_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data")
echoslice_target_defaults(echoslice_io_stream_tests)
gtest_discover_tests(echoslice_io_stream_tests DISCOVERY_TIMEOUT 60)
echoslice_test_labels(echoslice_io_stream_tests network)
