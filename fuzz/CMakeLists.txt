# libFuzzer targets (issue 10): clang only, with -DECHOSLICE_FUZZ=ON, which also builds every
# echoslice library with -fsanitize=fuzzer-no-link,address,undefined (EchosliceTargetDefaults).
# scripts/fuzz.sh builds them and runs each from its committed corpus (fuzz/corpus/NAME/),
# for a given time or number of inputs; write_seeds writes the seeds that corpus started from.
function(echoslice_fuzzer name)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE ${ARGN})
  echoslice_target_defaults(${name})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endfunction()

echoslice_fuzzer(fuzz_wire_decoder echoslice::io)
echoslice_fuzzer(fuzz_plus_sequence echoslice::io)
echoslice_fuzzer(fuzz_kmall echoslice::io)
echoslice_fuzzer(fuzz_survey_header echoslice::io)
target_include_directories(fuzz_survey_header PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
echoslice_fuzzer(fuzz_control_command echoslice::daemon_core)
echoslice_fuzzer(fuzz_daemon_config echoslice::daemon_core)
echoslice_fuzzer(fuzz_udp_reassembly echoslice::io)
echoslice_fuzzer(fuzz_frame_stream_command echoslice::daemon_core)

add_executable(write_seeds write_seeds.cpp)
target_include_directories(write_seeds PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
target_link_libraries(write_seeds PRIVATE echoslice::io)
echoslice_target_defaults(write_seeds)
