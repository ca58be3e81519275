#!/usr/bin/env bash
# The sanitizer tree (issue #13): AddressSanitizer + UndefinedBehaviorSanitizer + LeakSanitizer
# over the library, the command line and the tests; any report fails the run.
#
#   bash tools/sanitize.sh BUILD [--no-soak | --build-only]
#
# Configures BUILD with clang, -DPUPILXT_SANITIZE=ON and -DPUPILXT_FUZZ=ON (no Python module, no
# MPI): one tree serves the sanitizer run and the libFuzzer harnesses (tools/fuzz.sh BUILD S), so CI
# compiles the instrumented library once. It builds pupilxt, pupilxt_tests, soak_evaluate and the
# harnesses (-j2), then runs
#   1. the unit and CLI doctest suite, less the long validations ('*[long]*'), in chunks of 6 cases
#      run two at a time; the CLI tests run this tree's pupilxt (PUPILXT_BINARY), so the sanitizers
#      watch every command they start;
#   2. soak_evaluate --runs 100 --warmup 10 (LeakSanitizer over 100 evaluations in one process;
#      the resident-memory limit is not applied here: ASan's quarantine of freed memory grows it
#      by design, 87 MB -> 337 MB over 100 runs; the Release tree's soak_evaluate checks that).
# --build-only stops after the build: CI builds this tree in the background at the lowest priority
# while the Release tree builds and runs its tests, then calls this script again for the runs (its
# build is then a no-op).
# Every sanitizer aborts at its first report (abort_on_error, halt_on_error), so a report is a
# non-zero exit and fails this script (a CLI test sees the child's abort as a wrong exit status).
# Wall times of the build and each step are printed. The tree is compiled at -O1 with line tables
# only (CMakeLists.txt, PUPILXT_SANITIZE; about 30 % less per file than -O3 -g); in the CI rehearsal
# (2026-12-21) the tests took 221 s and the soak 2 s.
set -euo pipefail
if [[ $# -lt 1 ]]; then
  echo "usage: tools/sanitize.sh BUILD [--no-soak | --build-only]" >&2
  exit 2
fi
build=$1
soak=1
build_only=0
case "${2:-}" in
  "") ;;
  --no-soak) soak=0 ;;
  --build-only) build_only=1 ;;
  *) echo "usage: tools/sanitize.sh BUILD [--no-soak | --build-only]" >&2; exit 2 ;;
esac
cd "$(dirname "$0")/.."

export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:strict_string_checks=1:detect_stack_use_after_return=1
export UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1
# No suppressions: FFTW's plan cache and OpenMP's thread pool live until exit and are not reported.
export OMP_NUM_THREADS=${OMP_NUM_THREADS:-2}

start=$(date +%s)
# A unity build (CMake merges each target's sources 8 to a file): the headers and their templates are
# compiled once per batch instead of once per file: the tree alone on this 2-core machine took
# 279 s wall, 483 CPU-s (2026-12-21), against 440 s and 747 CPU-s file by file. The Release tree is
# not one: its files stay separate, as the project is written.
CC=clang CXX=clang++ cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release -DPUPILXT_SANITIZE=ON -DPUPILXT_FUZZ=ON \
  -DPUPILXT_PYTHON=OFF -DPUPILXT_MPI=OFF -DCMAKE_UNITY_BUILD=ON -DCMAKE_UNITY_BUILD_BATCH_SIZE=8 >/dev/null
targets=(pupilxt pupilxt_tests pupilxt_fuzz)
[[ $soak == 1 ]] && targets+=(soak_evaluate)
cmake --build "$build" -j2 --target "${targets[@]}"
built=$(date +%s)
echo "sanitize: build ${targets[*]}: $((built - start)) s"
[[ $build_only == 1 ]] && exit 0

# The test cases in chunks of a few, two chunks running at a time (PUPILXT_SANITIZE_JOBS), the next
# chunk starting whenever one ends: the cases' times range from milliseconds to a minute, so two
# fixed halves finished far apart (125 s and 319 s, 2026-12-21). A failed chunk's output is printed
# whole at the end (in order), and a report in any fails the step.
filter=(--test-case-exclude='*[long]*' --order-by=file)
cases=$("$build/pupilxt_tests" "${filter[@]}" --count | sed -n 's/.*unskipped test cases passing the current filters: \([0-9]*\).*/\1/p')
chunk=${PUPILXT_SANITIZE_CHUNK:-6}
jobs=${PUPILXT_SANITIZE_JOBS:-2}
logs=$(mktemp -d "${TMPDIR:-/tmp}/pupilxt-sanitize.XXXXXX")
last_of() { echo $(($1 + chunk - 1 < cases ? $1 + chunk - 1 : cases)); }  # a chunk's last case
run_chunk() {  # cases $1 .. $2, in their own TMPDIR: the tests' scratch names are fixed within one suite
  mkdir "$logs/tmp$1"
  local rc=0
  TMPDIR=$logs/tmp$1 "$build/pupilxt_tests" "${filter[@]}" --first="$1" --last="$2" >"$logs/log$1" 2>&1 || rc=$?
  echo "$rc" >"$logs/rc$1"
}
running=0
for ((first = 1; first <= cases; first += chunk)); do
  run_chunk "$first" "$(last_of "$first")" &
  running=$((running + 1))
  if ((running >= jobs)); then wait -n; running=$((running - 1)); fi
done
wait
status=0
passed=0
for ((first = 1; first <= cases; first += chunk)); do
  if [[ $(cat "$logs/rc$first" 2>/dev/null) == 0 ]]; then
    # (doctest's own summary counts every case the filters pass as passed, ranged or not)
    passed=$((passed + $(last_of "$first") - first + 1))
  else
    cat "$logs/log$first"
    status=1
  fi
done
echo "sanitize: $passed of $cases test cases passed in chunks of $chunk"
rm -rf "$logs"
[[ $status == 0 ]] || { echo "sanitize: the unit and CLI tests failed" >&2; exit 1; }
tested=$(date +%s)
echo "sanitize: unit and CLI tests: $((tested - built)) s"

if [[ $soak == 1 ]]; then
  "$build/soak_evaluate" --runs 100 --warmup 10 --tolerance 1000
  echo "sanitize: soak (LeakSanitizer): $(($(date +%s) - tested)) s"
fi
echo "sanitize: ok, no sanitizer report ($(($(date +%s) - start)) s in all)"
