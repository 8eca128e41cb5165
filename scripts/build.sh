#!/usr/bin/env bash
# Configures and builds echoslice. Environment: ECHOSLICE_BUILD_DIR (default build, or
# build-sanitize with ECHOSLICE_SANITIZE=1), ECHOSLICE_BUILD_TYPE (default RelWithDebInfo).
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
cmake -S . -B "$build_dir" -G Ninja \
  -DCMAKE_BUILD_TYPE="${ECHOSLICE_BUILD_TYPE:-RelWithDebInfo}" \
  -DECHOSLICE_SANITIZE="$sanitize_flag"
cmake --build "$build_dir" --parallel "$(nproc)"
