#!/usr/bin/env bash
# Quick start (1): install what is missing, build, and run the main job on its built-in
# default: synthesize a sonar survey (a vessel turning over fish schools), summarise it, and
# render it as a volume without a voxel grid into build/demo.png.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
scripts/build.sh
build_dir=${ECHOSLICE_BUILD_DIR:-build}
survey="$build_dir/demo-survey"
"$build_dir/cli/echoslice" synth "$survey" --kind sonar --pings 64 --track turn --seed 1 --force
"$build_dir/cli/echoslice" info "$survey"
"$build_dir/cli/echoslice" render "$survey" -o "$build_dir/demo.png"
# The same with temporal outlines (newer parts thicker and brighter), their legend along the
# track, a depth axis and a 10 m grid, seen from nearer.
"$build_dir/cli/echoslice" render "$survey" -o "$build_dir/demo-outlined.png" \
  --eye -150,-220,120 --target 0,-20,-50 --set outline.enabled=true \
  --set outline.band_duration_s=8 --set measures.depth_axis=true --set measures.grid=true \
  --set measures.grid_depth_m=60
echo "demo: the rendered survey is $build_dir/demo.png (with outlines: $build_dir/demo-outlined.png)"
