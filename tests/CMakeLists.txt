include(GoogleTest)
add_subdirectory(io)
add_subdirectory(reconstruction)
add_subdirectory(daemon)
