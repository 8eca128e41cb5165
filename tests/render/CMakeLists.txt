# Tests of the render module; *_gl_test.cpp need a GL context (EGL, llvmpipe in CI) and carry
# the label gl (`ctest -LE gl` runs the rest where there is no GL driver).
add_executable(echoslice_render_tests
  transfer_function_test.cpp
  camera_test.cpp
  occlusion_kernel_test.cpp
  cielab_test.cpp
  shadow_transfer_test.cpp
  measures_test.cpp
  frame_plan_test.cpp
  framing_test.cpp
  camera_follow_test.cpp
  view_defaults_test.cpp
  frame_quality_test.cpp
)
target_include_directories(echoslice_render_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../support)
target_link_libraries(echoslice_render_tests PRIVATE echoslice::render_core echoslice::io GTest::gmock GTest::gtest_main)
target_compile_definitions(echoslice_render_tests PRIVATE
  ECHOSLICE_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config")
echoslice_target_defaults(echoslice_render_tests)
gtest_discover_tests(echoslice_render_tests DISCOVERY_TIMEOUT 60)

add_executable(echoslice_render_gl_tests
  volume_renderer_gl_test.cpp
  shading_gl_test.cpp
  outline_gl_test.cpp
  outline_schools_gl_test.cpp
  default_colours_gl_test.cpp
  frame_quality_gl_test.cpp
  cpu_reference.cpp
)
target_include_directories(echoslice_render_gl_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../support)
target_link_libraries(echoslice_render_gl_tests PRIVATE echoslice::render echoslice::io
  tomlplusplus::tomlplusplus GTest::gmock GTest::gtest_main)
target_compile_definitions(echoslice_render_gl_tests PRIVATE
  ECHOSLICE_GOLDEN_DIR="${CMAKE_CURRENT_SOURCE_DIR}/golden"
  ECHOSLICE_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config")
echoslice_target_defaults(echoslice_render_gl_tests)
gtest_discover_tests(echoslice_render_gl_tests DISCOVERY_TIMEOUT 60
  PROPERTIES ENVIRONMENT "${ECHOSLICE_GL_TEST_ENVIRONMENT}")
echoslice_test_labels(echoslice_render_gl_tests gl)

# The window context needs an X server: run it under xvfb-run (installed by
# scripts/install-deps.sh), with a server of its own.
add_executable(echoslice_window_gl_tests window_context_gl_test.cpp)
target_include_directories(echoslice_window_gl_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../support)
target_link_libraries(echoslice_window_gl_tests PRIVATE echoslice::render_window echoslice::render GTest::gtest_main)
echoslice_target_defaults(echoslice_window_gl_tests)
find_program(XVFB_RUN xvfb-run REQUIRED)
add_test(NAME WindowContextGL.OpensAnOpenGL45CoreWindowThatRenders
  COMMAND ${XVFB_RUN} -a -s "-screen 0 320x240x24" $<TARGET_FILE:echoslice_window_gl_tests>)
set_tests_properties(WindowContextGL.OpensAnOpenGL45CoreWindowThatRenders PROPERTIES
  ENVIRONMENT "${ECHOSLICE_GL_TEST_ENVIRONMENT}" LABELS "gl;x11")

# The asynchronous (pixel buffer object) readback against the synchronous one (GL).
add_executable(echoslice_readback_gl_tests async_readback_gl_test.cpp)
target_include_directories(echoslice_readback_gl_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../support)
target_link_libraries(echoslice_readback_gl_tests PRIVATE echoslice::render echoslice::io GTest::gtest_main)
echoslice_target_defaults(echoslice_readback_gl_tests)
gtest_discover_tests(echoslice_readback_gl_tests DISCOVERY_TIMEOUT 60
  PROPERTIES ENVIRONMENT "${ECHOSLICE_GL_TEST_ENVIRONMENT}")
echoslice_test_labels(echoslice_readback_gl_tests gl)
