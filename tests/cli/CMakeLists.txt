# The echoslice executable, run as a user runs it (`render` creates GL contexts: gl; `send`
# talks to sockets on loopback: network).
add_executable(echoslice_cli_tests
  echoslice_cli_test.cpp
  recording_cli_test.cpp
  send_cli_test.cpp
  filter_cli_test.cpp
  default_view_cli_test.cpp
  schools_cli_test.cpp
)
target_include_directories(echoslice_cli_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../support)
target_link_libraries(echoslice_cli_tests PRIVATE echoslice::io nlohmann_json::nlohmann_json fmt::fmt GTest::gmock
  GTest::gtest_main Threads::Threads)
target_compile_definitions(echoslice_cli_tests PRIVATE
  ECHOSLICE_CLI_PATH="$<TARGET_FILE:echoslice>"
  ECHOSLICE_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data")
add_dependencies(echoslice_cli_tests echoslice)
echoslice_target_defaults(echoslice_cli_tests)
gtest_discover_tests(echoslice_cli_tests DISCOVERY_TIMEOUT 60
  PROPERTIES ENVIRONMENT "${ECHOSLICE_GL_TEST_ENVIRONMENT}")
echoslice_test_labels(echoslice_cli_tests gl network)
