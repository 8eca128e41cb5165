#!/usr/bin/env bash
# The soak test (docs/reliability.md): echosliced at 60 scans/s with 8 MJPEG clients for
# SECONDS (default 600), then SIGTERM; fails on memory drift > 5 %, a frame gap > two frame
# periods, a scan not accounted for or an unclean exit. Uses the build of scripts/build.sh
# (ECHOSLICE_BUILD_DIR, default build/); the report goes to BUILD/soak.json.
# Usage: scripts/soak.sh [SECONDS]
set -euo pipefail
cd "$(dirname "$0")/.."
build_dir=${ECHOSLICE_BUILD_DIR:-build}
cmake --build "$build_dir" --parallel "$(nproc)" --target echosliced_soak
"$build_dir/tests/soak/echosliced_soak" "${1:-600}" --json "$build_dir/soak.json"
