# cli: `echoslice`, the command-line toolkit — synth, info, send, render, convert, filter, schools and
# the benchmarks. A client of the libraries (and of the daemon's pipeline, which the ingest and
# stream benchmarks run in process, the stream benchmark reading it through echoslice::client);
# nothing links it.
add_executable(echoslice
  src/echoslice_main.cpp
  src/progress.cpp
  src/shared_flags.cpp
  src/commands/synth_command.cpp
  src/commands/info_command.cpp
  src/commands/send_command.cpp
  src/commands/render_command.cpp
  src/commands/convert_command.cpp
  src/commands/filter_command.cpp
  src/commands/schools_command.cpp
  src/bench/bench_command.cpp
  src/bench/render_bench.cpp
  src/bench/ingest_bench.cpp
  src/bench/stream_bench.cpp
  src/bench/filter_bench.cpp
  src/bench/schools_bench.cpp
  src/bench/live_bench.cpp
)
target_include_directories(echoslice PRIVATE src)
target_link_libraries(echoslice PRIVATE echoslice::daemon echoslice::filter echoslice::io
  echoslice::client CLI11::CLI11 fmt::fmt spdlog::spdlog nlohmann_json::nlohmann_json Boost::headers
  Threads::Threads)
target_compile_definitions(echoslice PRIVATE ECHOSLICE_VERSION="${PROJECT_VERSION}")
echoslice_target_defaults(echoslice)
install(TARGETS echoslice RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
