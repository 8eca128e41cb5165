# The viewer's logic without a window.
add_executable(echoslice_viewer_tests interaction_test.cpp viewer_script_test.cpp)
target_include_directories(echoslice_viewer_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../support)
target_link_libraries(echoslice_viewer_tests PRIVATE echoslice::viewer nlohmann_json::nlohmann_json
  GTest::gmock GTest::gtest_main)
echoslice_target_defaults(echoslice_viewer_tests)
gtest_discover_tests(echoslice_viewer_tests DISCOVERY_TIMEOUT 60)

# echoslice-view in a real window: the test runs under xvfb-run (an X server of its own) and
# starts the viewer, which inherits the display.
add_executable(echoslice_view_window_tests viewer_window_test.cpp)
target_include_directories(echoslice_view_window_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../support)
target_link_libraries(echoslice_view_window_tests PRIVATE echoslice::io nlohmann_json::nlohmann_json
  Boost::headers GTest::gmock GTest::gtest_main Threads::Threads)
target_compile_definitions(echoslice_view_window_tests PRIVATE
  ECHOSLICE_VIEW_PATH="$<TARGET_FILE:echoslice-view>" ECHOSLICED_PATH="$<TARGET_FILE:echosliced>"
  ECHOSLICE_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data")
add_dependencies(echoslice_view_window_tests echoslice-view echosliced)
echoslice_target_defaults(echoslice_view_window_tests)
# Each name must be a test of the file: a filter that matches none runs nothing and passes.
foreach(test_name ShowsTheSurveyOrbitsAwayAndBackAndZoomsOut
                  RemoteModeShowsTheDaemonsFramesAndSendsItsCommands
                  ThePanelStaysLeftOfThePictureCentreWithALongSourceName
                  RecordingsFillTheWindowByDefault
                  ABadScriptIsAStartUpErrorNamingItsLine)
  add_test(NAME ViewerWindow.${test_name}
    COMMAND ${XVFB_RUN} -a -s "-screen 0 640x480x24"
            $<TARGET_FILE:echoslice_view_window_tests> --gtest_filter=ViewerWindow.${test_name})
  set_tests_properties(ViewerWindow.${test_name} PROPERTIES
    ENVIRONMENT "${ECHOSLICE_GL_TEST_ENVIRONMENT}" LABELS "gl;x11;network")
endforeach()
