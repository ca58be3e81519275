#!/usr/bin/env bash
# Runs every libFuzzer harness of a fuzz build for SECONDS each, two at a time
# (PUPILXT_FUZZ_JOBS), each on a copy of its seed corpus (tests/fuzz/corpus/<surface>, never
# grown in place) and its past findings (tests/fuzz/regressions/<surface>), with its dictionary
# (tests/fuzz/dict/<surface>.dict) when it has one, and prints per harness the executions,
# executions per second and new findings (an input that takes over 10 s, 2 GiB, a sanitizer
# report, a crash or an internal error).
# Exit status 1 when any harness found something (its reproducers are kept under
# BUILD/fuzz-findings/<surface>/), 2 on bad usage.
#
#   CC=clang CXX=clang++ cmake -S . -B build-fuzz -DPUPILXT_FUZZ=ON -DPUPILXT_SANITIZE=ON \
#     -DPUPILXT_PYTHON=OFF -DPUPILXT_MPI=OFF
#   cmake --build build-fuzz -j2 --target pupilxt_fuzz
#   bash tools/fuzz.sh build-fuzz 30
set -uo pipefail

if [ $# -ne 2 ] || ! [[ "$2" =~ ^[0-9]+$ ]] || [ "$2" -lt 1 ]; then
  echo "usage: tools/fuzz.sh BUILD SECONDS   (BUILD configured with -DPUPILXT_FUZZ=ON)" >&2
  exit 2
fi
build=$(cd "$1" 2>/dev/null && pwd) || { echo "fuzz.sh: no build folder $1" >&2; exit 2; }
seconds=$2
root=$(cd "$(dirname "$0")/.." && pwd)
jobs=${PUPILXT_FUZZ_JOBS:-2}
harnesses=()
for bin in "$build"/fuzz/fuzz_*; do
  [ -x "$bin" ] && harnesses+=("$(basename "$bin")")
done
if [ ${#harnesses[@]} -eq 0 ]; then
  echo "fuzz.sh: no harnesses in $build/fuzz (cmake --build $1 --target pupilxt_fuzz)" >&2
  exit 2
fi

work=$(mktemp -d "${TMPDIR:-/tmp}/pupilxt-fuzz.XXXXXX")
trap 'rm -rf "$work"' EXIT

run_one() {
  local name=$1 surface=${1#fuzz_}
  local corpus="$work/$surface/corpus" findings="$build/fuzz-findings/$surface"
  mkdir -p "$corpus" "$findings"
  [ -d "$root/tests/fuzz/corpus/$surface" ] && cp -R "$root/tests/fuzz/corpus/$surface/." "$corpus/"
  # The reproducers of past findings (tests/fuzz/regressions/<surface>) are read too, never written.
  local seeds=("$corpus")
  [ -d "$root/tests/fuzz/regressions/$surface" ] && seeds+=("$root/tests/fuzz/regressions/$surface")
  local dict=()
  [ -f "$root/tests/fuzz/dict/$surface.dict" ] && dict=("-dict=$root/tests/fuzz/dict/$surface.dict")
  # -timeout: an input that takes more than 10 s is a hang; -rss_limit_mb: 2 GiB is a finding.
  "$build/fuzz/$name" "${seeds[@]}" "${dict[@]}" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 \
    -max_len=4096 -print_final_stats=1 -artifact_prefix="$findings/" >"$work/$surface/log" 2>&1
  echo $? >"$work/$surface/rc"
}

running=0
for name in "${harnesses[@]}"; do
  run_one "$name" &
  running=$((running + 1))
  if [ "$running" -ge "$jobs" ]; then wait -n; running=$((running - 1)); fi
done
wait

status=0
printf '%-24s %12s %10s %9s  %s\n' harness executions exec/s findings notes
for name in "${harnesses[@]}"; do
  surface=${name#fuzz_}
  log="$work/$surface/log"
  rc=$(cat "$work/$surface/rc" 2>/dev/null || echo 99)
  runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  speed=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log" | tail -1)
  # libFuzzer stops at its first finding and writes it (crash-, leak-, timeout-, oom-) as an artifact.
  artifacts=$(grep -o "Test unit written to [^ ]*" "$log" | sed 's/Test unit written to //' | tr '\n' ' ')
  found=$(echo "$artifacts" | wc -w)
  note=""
  if [ "$rc" != 0 ] || [ "$found" -gt 0 ]; then
    status=1
    [ "$found" -eq 0 ] && found=1
    note="exit $rc; $artifacts"
    echo "---- $name (last lines of its log) ----" >&2
    tail -40 "$log" >&2
  fi
  printf '%-24s %12s %10s %9s  %s\n' "$name" "${runs:-?}" "${speed:-?}" "$found" "$note"
done
exit $status
