# echosliced and its library. The library's GL-free parts in process: configuration and
# controls (no label), the HTTP and frame-stream servers with frames the test publishes
# (network). The daemon itself run as a user runs it: it renders (gl), on sockets (network).
add_executable(echoslice_daemon_tests config/render_config_test.cpp config/daemon_config_test.cpp
  config/config_changes_test.cpp config/config_keys_test.cpp control/controls_test.cpp
  serve/h264_sei_test.cpp)
target_include_directories(echoslice_daemon_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../support)
target_link_libraries(echoslice_daemon_tests PRIVATE echoslice::daemon_core fmt::fmt GTest::gmock
  GTest::gtest_main)
target_compile_definitions(echoslice_daemon_tests PRIVATE
  ECHOSLICE_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config" ECHOSLICE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
echoslice_target_defaults(echoslice_daemon_tests)
gtest_discover_tests(echoslice_daemon_tests DISCOVERY_TIMEOUT 60)

# echosliced, the live daemon, run in the background as a user runs it (it renders: GL).
add_executable(echosliced_tests echosliced_test.cpp echosliced_default_view_test.cpp)
target_include_directories(echosliced_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../support)
target_link_libraries(echosliced_tests PRIVATE echoslice::io nlohmann_json::nlohmann_json
  PkgConfig::OpenImageIO Boost::headers Threads::Threads OpenIGTLink::OpenIGTLink GTest::gmock
  GTest::gtest_main)
target_compile_definitions(echosliced_tests PRIVATE
  ECHOSLICED_PATH="$<TARGET_FILE:echosliced>"
  ECHOSLICE_CLI_PATH="$<TARGET_FILE:echoslice>"
  ECHOSLICE_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data")
add_dependencies(echosliced_tests echosliced echoslice)
echoslice_target_defaults(echosliced_tests)
gtest_discover_tests(echosliced_tests DISCOVERY_TIMEOUT 60
  PROPERTIES ENVIRONMENT "${ECHOSLICE_GL_TEST_ENVIRONMENT}")
echoslice_test_labels(echosliced_tests gl network)

# echosliced's resource limits (issue 20): idle connections at a descriptor limit, UDP floods.
add_executable(echosliced_limits_tests echosliced_limits_test.cpp)
target_include_directories(echosliced_limits_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../support)
target_link_libraries(echosliced_limits_tests PRIVATE echoslice::io nlohmann_json::nlohmann_json
  Boost::headers Threads::Threads GTest::gmock GTest::gtest_main)
target_compile_definitions(echosliced_limits_tests PRIVATE ECHOSLICED_PATH="$<TARGET_FILE:echosliced>")
add_dependencies(echosliced_limits_tests echosliced)
echoslice_target_defaults(echosliced_limits_tests)
gtest_discover_tests(echosliced_limits_tests DISCOVERY_TIMEOUT 60
  PROPERTIES ENVIRONMENT "${ECHOSLICE_GL_TEST_ENVIRONMENT}")
echoslice_test_labels(echosliced_limits_tests gl network)

# Fault injection on echosliced (issue 10): a slowed renderer, SIGTERM under load, reloads.
add_executable(echosliced_faults_tests echosliced_faults_test.cpp)
target_include_directories(echosliced_faults_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../support)
target_link_libraries(echosliced_faults_tests PRIVATE echoslice::io nlohmann_json::nlohmann_json
  PkgConfig::OpenImageIO Boost::headers Threads::Threads GTest::gmock GTest::gtest_main)
target_compile_definitions(echosliced_faults_tests PRIVATE ECHOSLICED_PATH="$<TARGET_FILE:echosliced>")
add_dependencies(echosliced_faults_tests echosliced)
echoslice_target_defaults(echosliced_faults_tests)
gtest_discover_tests(echosliced_faults_tests DISCOVERY_TIMEOUT 60
  PROPERTIES ENVIRONMENT "${ECHOSLICE_GL_TEST_ENVIRONMENT}")
echoslice_test_labels(echosliced_faults_tests gl network)

# echosliced's HTTP endpoints with real clients on loopback (the daemon renders: GL).
add_executable(echosliced_http_tests echosliced_http_test.cpp)
target_include_directories(echosliced_http_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../support)
target_link_libraries(echosliced_http_tests PRIVATE nlohmann_json::nlohmann_json
  PkgConfig::OpenImageIO Boost::headers Threads::Threads GTest::gmock GTest::gtest_main)
target_compile_definitions(echosliced_http_tests PRIVATE ECHOSLICED_PATH="$<TARGET_FILE:echosliced>"
  ECHOSLICE_WEB_DIR="${PROJECT_SOURCE_DIR}/daemon/web")
add_dependencies(echosliced_http_tests echosliced)
echoslice_target_defaults(echosliced_http_tests)
gtest_discover_tests(echosliced_http_tests DISCOVERY_TIMEOUT 60
  PROPERTIES ENVIRONMENT "${ECHOSLICE_GL_TEST_ENVIRONMENT}")
echoslice_test_labels(echosliced_http_tests gl network)

# echosliced's H.264 video with real clients: ffprobe and ffmpeg over RTSP and HLS.
add_executable(echosliced_video_tests echosliced_video_test.cpp)
target_include_directories(echosliced_video_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../support)
target_link_libraries(echosliced_video_tests PRIVATE nlohmann_json::nlohmann_json fmt::fmt
  PkgConfig::OpenImageIO Boost::headers Threads::Threads GTest::gtest_main)
target_compile_definitions(echosliced_video_tests PRIVATE ECHOSLICED_PATH="$<TARGET_FILE:echosliced>")
add_dependencies(echosliced_video_tests echosliced)
echoslice_target_defaults(echosliced_video_tests)
gtest_discover_tests(echosliced_video_tests DISCOVERY_TIMEOUT 60
  PROPERTIES ENVIRONMENT "${ECHOSLICE_GL_TEST_ENVIRONMENT}")
echoslice_test_labels(echosliced_video_tests gl network)

# The HTTP server in process, frames published by the test (no GL context).
add_executable(echoslice_http_tests serve/http_server_test.cpp serve/http_control_test.cpp
  serve/frame_encoder_test.cpp)
target_include_directories(echoslice_http_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../support)
target_link_libraries(echoslice_http_tests PRIVATE echoslice::daemon_core nlohmann_json::nlohmann_json
  PkgConfig::OpenImageIO Boost::headers Threads::Threads spdlog::spdlog GTest::gmock GTest::gtest_main)
echoslice_target_defaults(echoslice_http_tests)
gtest_discover_tests(echoslice_http_tests DISCOVERY_TIMEOUT 60)
echoslice_test_labels(echoslice_http_tests network)

# The browser viewer (GET /) in headless Chromium, driven through chromedriver's W3C WebDriver
# API by a standard-library Python client; each case starts its own daemon. Exit 77 (skipped)
# only where Debian's chromium or chromium-driver is not installed (scripts/install-deps.sh
# installs both).
find_package(Python3 REQUIRED COMPONENTS Interpreter)
foreach(viewer_case frames light-drag ultrasound schools)
  add_test(NAME echosliced_viewer.${viewer_case}
    COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/echosliced_viewer_test.py
            --echosliced $<TARGET_FILE:echosliced> --case ${viewer_case}
            --shared-data ${PROJECT_SOURCE_DIR}/../shared/data)
  set_tests_properties(echosliced_viewer.${viewer_case} PROPERTIES SKIP_RETURN_CODE 77
    TIMEOUT 120 ENVIRONMENT "${ECHOSLICE_GL_TEST_ENVIRONMENT}" LABELS "gl;network;browser")
endforeach()
# The raw frame stream in process, frames published by the test (no GL context).
add_executable(echoslice_frame_stream_tests serve/frame_stream_server_test.cpp)
target_include_directories(echoslice_frame_stream_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../support)
target_link_libraries(echoslice_frame_stream_tests PRIVATE echoslice::daemon_core nlohmann_json::nlohmann_json
  PkgConfig::OpenImageIO
  Boost::headers Threads::Threads GTest::gmock GTest::gtest_main)
echoslice_target_defaults(echoslice_frame_stream_tests)
gtest_discover_tests(echoslice_frame_stream_tests DISCOVERY_TIMEOUT 60)
echoslice_test_labels(echoslice_frame_stream_tests network)
