#!/usr/bin/env bash
# Quick start (2): install what is missing, build, and run the whole test suite with ctest.
# ECHOSLICE_SANITIZE=1 builds and tests with AddressSanitizer + UndefinedBehaviorSanitizer.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
scripts/build.sh
if [ "${ECHOSLICE_SANITIZE:-0}" = 1 ]; then
  build_dir=${ECHOSLICE_BUILD_DIR:-build-sanitize}
else
  build_dir=${ECHOSLICE_BUILD_DIR:-build}
fi
ctest --test-dir "$build_dir" --output-on-failure --parallel "$(nproc)" --timeout 300
