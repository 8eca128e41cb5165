# Checks of the build itself. The dependency rules between the libraries are checked when
# CMake configures (cmake/EchosliceDependencyRules.cmake); the shaders when render builds
# (cmake/validate_shaders.cmake). Here: the test programs without the gl label need no GL
# library at run time.
find_program(READELF readelf REQUIRED)
set(gl_free_tests echoslice_io_core_tests echoslice_io_tests echoslice_io_stream_tests
  echoslice_reconstruction_tests echoslice_filter_tests echoslice_render_tests
  echoslice_daemon_tests echoslice_http_tests echoslice_frame_stream_tests echoslice_viewer_tests
  echoslice_client_tests)
set(binaries "")
foreach(test_program IN LISTS gl_free_tests)
  list(APPEND binaries "$<TARGET_FILE:${test_program}>")
endforeach()
string(REPLACE ";" "|" binaries "${binaries}")
add_test(NAME BuildRules.TestProgramsWithoutTheGlLabelNeedNoGlLibrary
  COMMAND ${CMAKE_COMMAND} -DREADELF=${READELF} "-DBINARIES=${binaries}"
          -P ${CMAKE_CURRENT_SOURCE_DIR}/check_needed_libraries.cmake)
