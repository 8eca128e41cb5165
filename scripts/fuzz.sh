#!/usr/bin/env bash
# Builds the libFuzzer targets (clang, AddressSanitizer + UBSan; build-fuzz/), seeds their
# corpora and runs each for SECONDS (default 600: issue 10's ten minutes), or for N inputs
# with a fixed seed (--runs N: the same inputs every time, as CI runs it). A crash, leak or
# timeout stops that fuzzer, leaves its reproducer in build-fuzz/findings/NAME/ and makes the
# script fail. ECHOSLICE_FUZZERS="a b" runs only those. Usage: scripts/fuzz.sh [SECONDS | --runs N]
set -euo pipefail
cd "$(dirname "$0")/.."
limit=(-max_total_time="${1:-600}")
what="${1:-600} s"
if [ "${1:-}" = --runs ]; then
  limit=(-runs="${2:?--runs needs a count}" -seed=1)
  what="${2} inputs, seed 1"
fi
build_dir=${ECHOSLICE_FUZZ_BUILD_DIR:-build-fuzz}
data=../shared/data

CC=clang CXX=clang++ cmake -S . -B "$build_dir" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DECHOSLICE_FUZZ=ON -DECHOSLICE_BUILD_TESTS=OFF -DECHOSLICE_WERROR=OFF >/dev/null
fuzzers=(fuzz_wire_decoder fuzz_survey_header fuzz_control_command fuzz_daemon_config
  fuzz_plus_sequence fuzz_kmall)
cmake --build "$build_dir" --parallel "$(nproc)" --target "${fuzzers[@]}" write_seeds

corpus="$build_dir/corpus"
for fuzzer in "${fuzzers[@]}"; do mkdir -p "$corpus/$fuzzer"; done
"$build_dir/fuzz/write_seeds" "$corpus/fuzz_wire_decoder" "$corpus/fuzz_survey_header" >/dev/null
cp config/echoslice.toml "$corpus/fuzz_daemon_config/echoslice.toml"
printf '[render]\nwidth = 64\n[[source]]\ntype = "tcp"\nlisten = "127.0.0.1:0"\nfilter = true\n' \
  >"$corpus/fuzz_daemon_config/source.toml"
i=0
for command in '{"set": {"light.tilt": 40, "render.skip": 2}}' '{"camera": {"orbit_deg": [15, -5], "zoom": 1.2}}' \
    '{"camera": "reset"}' '{"set": {"render.transfer_function": "schools", "render.threshold": 0.3}}' \
    '{"set": {"camera.eye": [1, 2, 3], "render.planes": "auto"}}'; do
  printf '%s' "$command" >"$corpus/fuzz_control_command/seed-$((i++)).json"
done
# The real recordings' heads: the header and the first frames or datagrams.
for mha in "$data"/ultrasound/*.mha; do
  [ -f "$mha" ] && head -c 20000 "$mha" >"$corpus/fuzz_plus_sequence/$(basename "$mha")"
done
for km in "$data"/sonar/kmall/*.kmall "$data"/sonar/kmall/*.kmwcd; do
  [ -f "$km" ] && head -c 65536 "$km" >"$corpus/fuzz_kmall/$(basename "$km")"
done

failed=0
for fuzzer in ${ECHOSLICE_FUZZERS:-${fuzzers[*]}}; do
  findings="$build_dir/findings/$fuzzer"
  mkdir -p "$findings"
  echo "fuzz: $fuzzer ($what)"
  if ! "$build_dir/fuzz/$fuzzer" "$corpus/$fuzzer" "${limit[@]}" -max_len=65536 \
      -timeout=10 -rss_limit_mb=2048 -artifact_prefix="$findings/" -print_final_stats=1 \
      >"$findings/log.txt" 2>&1; then
    echo "fuzz: $fuzzer FAILED (reproducer and log in $findings/)"
    tail -30 "$findings/log.txt"
    failed=1
  else
    grep -E "^stat::number_of_executed_units|^stat::peak_rss_mb" "$findings/log.txt" | tr '\n' ' '
    echo
  fi
done
exit "$failed"
