#!/usr/bin/env bash
# Quick start (1): install what is missing, build, and start the live daemon on its built-in
# default: a synthetic vessel circling over fish schools, 10 pings a second, rendered as they
# arrive into build/echosliced-latest.png (replaced whole each second; served over HTTP on
# http://127.0.0.1:8080/ (/stream.mjpg, /frame.jpg, /status…); status in
# build/echosliced-status.json and a status line in the log every 10 s). Ctrl-C stops it.
# Extra arguments go to echosliced, e.g. --run-for 60, or
#   --source '{type = "tcp", listen = "127.0.0.1:5600"}'
# and then from another terminal: build/cli/echoslice send SURVEY --to 127.0.0.1:5600
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
scripts/build.sh
build_dir=${ECHOSLICE_BUILD_DIR:-build}
echo "run-daemon: frames in $build_dir/echosliced-latest.png and over HTTP at the URL the" \
  "daemon logs (\"serving http://...\"; by default http://127.0.0.1:8080/stream.mjpg); Ctrl-C stops"
exec "$build_dir/daemon/echosliced" --config config/echoslice.toml \
  --set "output.frame_file=$build_dir/echosliced-latest.png" \
  --set "output.status_file=$build_dir/echosliced-status.json" "$@"
