# The soak test (issue 10): a program, not a ctest test — it runs for minutes (scripts/soak.sh;
# CI runs one minute of it). It links GoogleTest only for the shared test support.
add_executable(echosliced_soak echosliced_soak.cpp)
target_include_directories(echosliced_soak PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../support)
target_link_libraries(echosliced_soak PRIVATE echoslice::io nlohmann_json::nlohmann_json
  Boost::headers Threads::Threads GTest::gtest)
target_compile_definitions(echosliced_soak PRIVATE ECHOSLICED_PATH="$<TARGET_FILE:echosliced>")
add_dependencies(echosliced_soak echosliced)
echoslice_target_defaults(echosliced_soak)
