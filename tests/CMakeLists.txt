include(GoogleTest)

# Labels: gl (needs a GL context), x11 (an X server: Xvfb), network (sockets on loopback),
# browser (headless Chromium). `ctest -LE gl` runs where there is no GL driver.
# echoslice_test_labels(target label…) labels every test gtest_discover_tests finds in
# `target`: a script included after the discovered tests (its PROPERTIES cannot carry a list).
function(echoslice_test_labels target)
  set(script ${CMAKE_CURRENT_BINARY_DIR}/${target}_labels.cmake)
  file(WRITE ${script} "if(${target}_TESTS)\n"
                       "  set_tests_properties(\${${target}_TESTS} PROPERTIES LABELS \"${ARGN}\")\n"
                       "endif()\n")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${script})
endfunction()

# Under the sanitizers, Mesa's llvmpipe leaves a few driver allocations behind whose one-frame
# stacks (the driver has no frame pointers) LeakSanitizer cannot attribute or suppress: leak
# checking is off for the tests that create GL contexts; AddressSanitizer and UBSan stay on.
set(ECHOSLICE_GL_TEST_ENVIRONMENT "")
if(ECHOSLICE_SANITIZE)
  set(ECHOSLICE_GL_TEST_ENVIRONMENT "ASAN_OPTIONS=detect_leaks=0")
endif()

add_subdirectory(io)
add_subdirectory(filter)
add_subdirectory(reconstruction)
add_subdirectory(render)
add_subdirectory(daemon)
add_subdirectory(client)
add_subdirectory(cli)
add_subdirectory(viewer)
add_subdirectory(soak)
add_subdirectory(build)
