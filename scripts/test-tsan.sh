#!/usr/bin/env bash
# The threaded path under ThreadSanitizer (GCC): sources' IO threads → the bounded queue →
# the render thread → the latest-frame slot → the HTTP and raw frame servers. Builds only what
# that path needs in build-tsan/ (the daemon, the CLI, their tests) and runs those tests; the
# daemons the tests start are the instrumented builds, and a race report makes a daemon exit
# with status 66, which fails its test. Suppressions (scripts/tsan.supp) name the
# uninstrumented libraries only, each with its reason.
set -euo pipefail
cd "$(dirname "$0")/.."
build_dir=${ECHOSLICE_TSAN_BUILD_DIR:-build-tsan}
cmake -S . -B "$build_dir" -G Ninja -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_CXX_FLAGS_RELEASE="-O1 -g1" -DECHOSLICE_THREAD_SANITIZER=ON >/dev/null
targets=(echosliced echoslice echosliced_tests echosliced_faults_tests echosliced_http_tests echoslice_http_tests
  echoslice_frame_stream_tests echoslice_io_core_tests echoslice_io_stream_tests echosliced_limits_tests
  echoslice_client_tests)
cmake --build "$build_dir" --parallel "$(nproc)" --target "${targets[@]}"
export TSAN_OPTIONS="suppressions=$PWD/scripts/tsan.supp halt_on_error=0 exitcode=66 second_deadlock_stack=1 ${TSAN_OPTIONS:-}"
# The tests of those executables: the daemon end to end, its HTTP and frame servers, the
# network, replay and watched-directory sources and their SourceThread, the client library
# against the servers; not the two that bound a time to a fraction of a second (pacing, a
# prompt stop), which the instrumentation's slowdown breaks.
ctest --test-dir "$build_dir" --output-on-failure --parallel "$(nproc)" --timeout 300 \
  -E '\.(PacesAtTheRecordedIntervalsTimesSpeed|StopIsPromptWhileIdleAndWhileTheQueueIsFull)$' \
  -R '^(Echosliced|EchoslicedHttp|EchoslicedControl|EchoslicedFaults|EchoslicedLimits|TcpServerLimits|UsbScanSource|ReplayLoop|HttpServer|HttpControl|FrameStreamServer|TcpScanServer|TcpScanClient|UdpScanReceiver|IgtlClient|ReplaySource|WatchedDirectorySource|ScanQueue|SourceThread|ClientFrameStream|ClientMjpeg)\.'
