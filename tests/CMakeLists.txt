include(GoogleTest)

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
add_subdirectory(viewer)
add_subdirectory(soak)
