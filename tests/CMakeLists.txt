include(GoogleTest)
add_subdirectory(io)
add_subdirectory(daemon)
