#!/usr/bin/env bash
# Configures and builds echoslice. Environment: ECHOSLICE_BUILD_DIR (default build, or
# build-sanitize with ECHOSLICE_SANITIZE=1), ECHOSLICE_BUILD_TYPE (default RelWithDebInfo;
# with ECHOSLICE_SANITIZE=1, Release at -O1 -g1).
set -euo pipefail
cd "$(dirname "$0")/.."

sanitize=${ECHOSLICE_SANITIZE:-0}
if [ "$sanitize" = 1 ]; then
  build_dir=${ECHOSLICE_BUILD_DIR:-build-sanitize}
  sanitize_flag=ON
else
  build_dir=${ECHOSLICE_BUILD_DIR:-build}
  sanitize_flag=OFF
fi
build_type=(-DCMAKE_BUILD_TYPE="${ECHOSLICE_BUILD_TYPE:-RelWithDebInfo}")
if [ "$sanitize" = 1 ] && [ -z "${ECHOSLICE_BUILD_TYPE:-}" ]; then
  # -O1 and line tables only: the sanitizers' usual setting, and a third less build time on
  # 2 cores than -O2 -g (CI builds this beside the plain build).
  build_type=(-DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_FLAGS_RELEASE="-O1 -g1")
fi
cmake -S . -B "$build_dir" -G Ninja "${build_type[@]}" \
  -DECHOSLICE_SANITIZE="$sanitize_flag"
cmake --build "$build_dir" --parallel "$(nproc)"
