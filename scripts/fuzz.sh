#!/usr/bin/env bash
# Builds the libFuzzer targets (clang, AddressSanitizer + UBSan; build-fuzz/) and runs each from
# its committed corpus (fuzz/corpus/NAME/, never written to) for SECONDS (default 600: issue
# 10's ten minutes), or for N inputs from seed 1 (--runs N, as CI runs it: a fresh copy of the
# committed corpus in build-fuzz/runs/NAME/, no corpus reloads, no address randomisation where
# setarch may turn it off, so that a pass repeats the last as far as libFuzzer lets it). A timed
# run works in build-fuzz/corpus/NAME/: the committed inputs copied in, earlier finds kept.
# A crash, leak or timeout stops that fuzzer, leaves its reproducer in build-fuzz/findings/NAME/
# and makes the script fail. --merge writes the seeds afresh (fuzz/write_seeds, the shipped
# configuration, control commands, the heads of the real recordings in ../shared/data) and
# minimises them, the committed corpus and what the runs found into fuzz/corpus/NAME/ (libFuzzer's
# -merge=1: the fewest, smallest inputs that reach the same edges); commit the result.
# ECHOSLICE_FUZZERS="a b" runs or merges only those; ECHOSLICE_BUILD_JOBS (default: every core)
# caps the build's parallel jobs.
# Usage: scripts/fuzz.sh [SECONDS | --runs N | --merge]
set -euo pipefail
cd "$(dirname "$0")/.."
mode=time
limit=(-max_total_time="${1:-600}")
what="${1:-600} s"
if [ "${1:-}" = --runs ]; then
  mode=runs
  # -reload=0: rereading the corpus folder every second would make the inputs depend on timing.
  limit=(-runs="${2:?--runs needs a count}" -seed=1 -reload=0)
  what="${2} inputs, seed 1"
elif [ "${1:-}" = --merge ]; then
  mode=merge
fi
build_dir=${ECHOSLICE_FUZZ_BUILD_DIR:-build-fuzz}
data=../shared/data

CC=clang CXX=clang++ cmake -S . -B "$build_dir" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DECHOSLICE_FUZZ=ON -DECHOSLICE_BUILD_TESTS=OFF -DECHOSLICE_WERROR=OFF >/dev/null
fuzzers=(fuzz_wire_decoder fuzz_survey_header fuzz_control_command fuzz_daemon_config
  fuzz_plus_sequence fuzz_kmall fuzz_udp_reassembly fuzz_frame_stream_command)
cmake --build "$build_dir" --parallel "${ECHOSLICE_BUILD_JOBS:-$(nproc)}" \
  --target "${fuzzers[@]}" write_seeds
common=(-max_len=65536 -timeout=10 -rss_limit_mb=2048)

# The seeds the committed corpus was made from, written afresh into $1/NAME/.
write_seeds() {
  local seeds=$1
  rm -rf "$seeds"
  for fuzzer in "${fuzzers[@]}"; do mkdir -p "$seeds/$fuzzer"; done
  "$build_dir/fuzz/write_seeds" "$seeds" >/dev/null
  cp config/echoslice.toml "$seeds/fuzz_daemon_config/echoslice.toml"
  printf '[render]\nwidth = 64\n[[source]]\ntype = "tcp"\nlisten = "127.0.0.1:0"\nfilter = true\n' \
    >"$seeds/fuzz_daemon_config/source.toml"
  local i=0
  for command in '{"set": {"light.tilt": 40, "render.skip": 2}}' \
      '{"camera": {"orbit_deg": [15, -5], "zoom": 1.2}}' '{"camera": "reset"}' \
      '{"set": {"render.transfer_function": "schools", "render.threshold": 0.3}}' \
      '{"set": {"camera.eye": [1, 2, 3], "render.planes": "auto"}}'; do
    printf '%s' "$command" >"$seeds/fuzz_control_command/seed-$((i++)).json"
  done
  # The real recordings' heads: the header and the first frames or datagrams (each recording's
  # first water-column datagram is larger than an input may be, so a head holds part of one).
  for mha in "$data"/ultrasound/*.mha; do
    [ -f "$mha" ] && head -c 20000 "$mha" >"$seeds/fuzz_plus_sequence/$(basename "$mha")"
  done
  for km in "$data"/sonar/kmall/*.kmall "$data"/sonar/kmall/*.kmwcd; do
    [ -f "$km" ] && head -c 65536 "$km" >"$seeds/fuzz_kmall/$(basename "$km")"
  done
  return 0
}

if [ "$mode" = merge ]; then
  failed_merge=0
  write_seeds "$build_dir/seeds"
  for fuzzer in ${ECHOSLICE_FUZZERS:-${fuzzers[*]}}; do
    findings="$build_dir/findings/$fuzzer"
    merged="$build_dir/merge/$fuzzer"
    rm -rf "$merged"
    mkdir -p "$findings" "$merged" "fuzz/corpus/$fuzzer"
    inputs=("fuzz/corpus/$fuzzer" "$build_dir/seeds/$fuzzer")
    for found in "$build_dir/corpus/$fuzzer" "$build_dir/runs/$fuzzer"; do
      [ -d "$found" ] && inputs+=("$found")
    done
    # Edges only (-use_counters=0): every edge the inputs reach, without the many near-copies
    # that hit counts keep (those are most of the bytes for the PLUS and KMALL fuzzers, whose
    # inputs are recordings' heads); a run finds the counts again from there.
    if ! "$build_dir/fuzz/$fuzzer" -merge=1 -use_counters=0 "$merged" "${inputs[@]}" \
        "${common[@]}" -artifact_prefix="$findings/" >"$findings/merge.txt" 2>&1; then
      echo "fuzz: $fuzzer merge FAILED (log in $findings/merge.txt)"
      tail -30 "$findings/merge.txt"
      exit 1
    fi
    # An input that crashes is left out of the merge; say so rather than lose it quietly.
    if grep -q "^==[0-9]*==ERROR\|deadly signal" "$findings/merge.txt"; then
      echo "fuzz: $fuzzer: an input crashed during the merge (log in $findings/merge.txt)"
      failed_merge=1
    fi
    before="$(find "fuzz/corpus/$fuzzer" -type f | wc -l) files"
    rm -rf "fuzz/corpus/$fuzzer"
    mv "$merged" "fuzz/corpus/$fuzzer"
    bytes=$(find "fuzz/corpus/$fuzzer" -type f -printf '%s\n' | awk '{ n += $1 } END { print n+0 }')
    echo "fuzz: $fuzzer corpus $before -> $(find "fuzz/corpus/$fuzzer" -type f | wc -l) files," \
      "$bytes bytes"
  done
  exit "$failed_merge"
fi

# A comparison with a pointer becomes a dictionary entry, so with address randomisation two
# --runs passes from the same corpus and seed part after a few hundred inputs: run without it
# where the system lets us.
no_aslr=()
if [ "$mode" = runs ]; then
  if setarch "$(uname -m)" -R true 2>/dev/null; then
    no_aslr=(setarch "$(uname -m)" -R)
  else
    echo "fuzz: address randomisation stays on (setarch -R refused): runs may differ" >&2
  fi
fi

failed=0
for fuzzer in ${ECHOSLICE_FUZZERS:-${fuzzers[*]}}; do
  findings="$build_dir/findings/$fuzzer"
  if [ "$mode" = runs ]; then
    corpus="$build_dir/runs/$fuzzer"
    rm -rf "$corpus"
  else
    corpus="$build_dir/corpus/$fuzzer"
  fi
  mkdir -p "$findings" "$corpus"
  if [ -d "fuzz/corpus/$fuzzer" ]; then cp -rp "fuzz/corpus/$fuzzer/." "$corpus/"; fi
  echo "fuzz: $fuzzer ($what, $(find "$corpus" -type f | wc -l) inputs to start from)"
  if ! "${no_aslr[@]}" "$build_dir/fuzz/$fuzzer" "$corpus" "${limit[@]}" "${common[@]}" \
      -artifact_prefix="$findings/" -print_final_stats=1 >"$findings/log.txt" 2>&1; then
    echo "fuzz: $fuzzer FAILED (reproducer and log in $findings/)"
    tail -30 "$findings/log.txt"
    failed=1
  else
    grep -E "^stat::number_of_executed_units|^stat::peak_rss_mb" "$findings/log.txt" | tr '\n' ' '
    echo
  fi
done
exit "$failed"
