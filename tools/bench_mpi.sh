#!/usr/bin/env bash
# MPI benchmark (issue #12; not a test): on this machine, a paper-size 5-beam evaluate with a
# pinhole at 1 process x 2 threads (without mpirun and under mpirun -np 1) against 2 processes x
# 1 thread, and search --beams 14 at 2 threads against 2 processes; the bytes the processes sent;
# then a model of the wall time at 64 and 512 cores from the measured parts (docs/cluster.md).
#
#   [REPEATS=3] bash tools/bench_mpi.sh [BUILD] [REALISATIONS]      (defaults: build, 4000)
#
# Processes are not bound to cores (--bind-to none): Open MPI binds 1 or 2 processes to one core
# each by default, which would put a 2-thread process on a single core.
set -euo pipefail
cores=$(getconf _NPROCESSORS_ONLN)
build=${1:-build}
realisations=${2:-4000}
binary=$(readlink -f "$build/pupilxt")
mpirun=(mpirun --oversubscribe --allow-run-as-root --bind-to none)
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT
export OMP_NUM_THREADS=1
export OMPI_MCA_rmaps_base_oversubscribe=1

evaluate=(evaluate --layout 0,3,9,11,16 --pinhole --realisations "$realisations" --bins 20 --quiet)
search=(search --beams 14 --quiet)

# run_once NAME COMMAND...: one run; its wall and CPU seconds (user + system, all processes,
# busy-waiting in MPI included) appended to NAME.times, its stderr kept in NAME.err.
run_once() {
  local name=$1
  shift
  /usr/bin/time -f "%e %U %S" -o "$scratch/$name.time" "$@" --json "$scratch/$name.json" \
    >"$scratch/$name.out" 2>"$scratch/$name.err"
  cat "$scratch/$name.time" >>"$scratch/$name.times"
}
# This machine's speed drifts by up to 20 % from minute to minute (a shared host), so the
# configurations to compare are run interleaved, $repeats times, and medians are compared.
repeats=${REPEATS:-3}
echo "pupilxt MPI benchmark on $cores cores: $($binary --version); medians of $repeats interleaved runs"
for _ in $(seq "$repeats"); do
  run_once evaluate-1x2 "$binary" "${evaluate[@]}" --threads 2
  run_once evaluate-mpi-1x2 "${mpirun[@]}" -np 1 "$binary" "${evaluate[@]}" --threads 2
  run_once evaluate-mpi-2x1 "${mpirun[@]}" -np 2 "$binary" "${evaluate[@]}" --threads 1
  run_once search-1x2 "$binary" "${search[@]}" --threads 2
  run_once search-mpi-1x2 "${mpirun[@]}" -np 1 "$binary" "${search[@]}" --threads 2
  run_once search-mpi-2x1 "${mpirun[@]}" -np 2 "$binary" "${search[@]}" --threads 1
done
run_once evaluate-1x1 "$binary" "${evaluate[@]}" --threads 1
run_once evaluate-setup "$binary" evaluate --layout 0,3,9,11,16 --pinhole --realisations 20 --bins 20 --quiet --threads 1
run_once search-1x1 "$binary" "${search[@]}" --threads 1

/usr/bin/python3 - "$scratch" "$realisations" "$(dirname "$0")/../tests/python" <<'EOF'
import json, math, os, re, sys
scratch, realisations = sys.argv[1], int(sys.argv[2])
sys.path.insert(0, sys.argv[3])
import test_numbers  # the comparison of every "numbers do not move" test
def times(name):
    rows = [line.split() for line in open(os.path.join(scratch, name + ".times")) if line.strip()]
    return [float(r[0]) for r in rows], [float(r[1]) + float(r[2]) for r in rows]
def median(values):
    v = sorted(values)
    return v[len(v) // 2] if len(v) % 2 else 0.5 * (v[len(v) // 2 - 1] + v[len(v) // 2])
wall = lambda name: median(times(name)[0])
cpu = lambda name: median(times(name)[1])
for name in ("evaluate-1x1", "evaluate-1x2", "evaluate-mpi-1x2", "evaluate-mpi-2x1", "evaluate-setup",
             "search-1x1", "search-1x2", "search-mpi-1x2", "search-mpi-2x1"):
    walls, cpus = times(name)
    print("%-18s wall %s s (median %.2f), CPU median %.2f s" % (name, " ".join("%.2f" % w for w in walls), wall(name), cpu(name)))
def traffic(name):
    m = re.search(r"([0-9.e+]+) MB sent in (\d+) messages", open(os.path.join(scratch, name + ".err")).read())
    return float(m.group(1)) * 1e6, int(m.group(2))
def same(a, b):
    return not test_numbers.compare(a, os.path.join(scratch, a + ".json"), os.path.join(scratch, b + ".json"))[1]
same_eval = same("evaluate-1x1", "evaluate-1x2") and same("evaluate-1x1", "evaluate-mpi-2x1")
s14 = [json.load(open(os.path.join(scratch, n + ".json"))) for n in ("search-1x2", "search-mpi-2x1")]
same_search = s14[0]["layouts"] == s14[1]["layouts"] and s14[0]["stats"]["nodes"] == s14[1]["stats"]["nodes"]

e1, e2, m1, m2, setup = (wall(n) for n in ("evaluate-1x1", "evaluate-1x2", "evaluate-mpi-1x2", "evaluate-mpi-2x1", "evaluate-setup"))
print()
print("evaluate, 4000 realisations: 2 processes x 1 thread vs 1 x 2 threads (no mpirun): %+.1f %%; vs mpirun -np 1 x 2 threads: %+.1f %% wall, %+.1f %% CPU"
      % (100 * (m2 / e2 - 1), 100 * (m2 / m1 - 1), 100 * (cpu("evaluate-mpi-2x1") / cpu("evaluate-mpi-1x2") - 1)))
print("  results identical at 1x1, 1x2, 2x1: %s" % same_eval)
eval_bytes, eval_messages = traffic("evaluate-mpi-2x1")
print("  bytes sent at 2 processes: %.3g MB in %d messages" % (eval_bytes / 1e6, eval_messages))
t1, t2, tm1, tm = wall("search-1x1"), wall("search-1x2"), wall("search-mpi-1x2"), wall("search-mpi-2x1")
search_bytes, search_messages = traffic("search-mpi-2x1")
print("search 14: 2 processes %.2f s vs 2 threads %.2f s (%+.1f %%; vs mpirun -np 1 x 2 threads %.2f s: %+.1f %% wall, %+.1f %% CPU), 1 thread %.2f s"
      % (tm, t2, 100 * (tm / t2 - 1), tm1, 100 * (tm / tm1 - 1), 100 * (cpu("search-mpi-2x1") / cpu("search-mpi-1x2") - 1), t1))
print("  %.3g kB in %d messages; same layouts and nodes: %s" % (search_bytes / 1e3, search_messages, same_search))

# ---- the model ----
# evaluate at the paper's size (10,000 realisations in 20 bins: 500 chunks of 20): per-realisation
# cost and the fixed setup (engine, tables: every process builds its own) from the 1-thread runs.
bins, chunks = 20, 500
per_realisation = (e1 - setup) / (realisations - 20)
# Doubles per chunk (and per bin): at 2 processes the other process sends about half the chunks of
# this run and the root sends it every bin: bytes ~ (chunks/2 + bins) * 8 * width.
chunk_here = max(1, (realisations // bins + 24) // 25)
chunks_here = bins * ((realisations // bins + chunk_here - 1) // chunk_here)
width = eval_bytes / 8 / (chunks_here / 2 + bins)
link, latency = 10e9, 5e-6  # an InfiniBand-class network: 10 GB/s into the root, 5 us a message
def evaluate_model(cores, threads):
    processes = cores // threads
    rounds = math.ceil(bins / (2 * cores))
    compute = math.ceil(chunks / cores) * 20 * per_realisation
    gather = chunks * 8 * width / link + rounds * processes * latency
    broadcast = bins * 8 * width / link * math.ceil(math.log2(max(2, processes)))
    return setup + compute + gather + broadcast, compute, gather + broadcast
print()
print("model, evaluate 5 beams with pinhole at the paper's size (10,000 realisations, 20 bins):")
print("  measured: %.2f ms per realisation per core, setup %.2f s per process, %.0f doubles per chunk" %
      (1e3 * per_realisation, setup, width))
print("  1 core: %.0f s" % (setup + 10000 * per_realisation))
for cores in (64, 512):
    for threads in (1, 8):
        total, compute, comm = evaluate_model(cores, threads)
        print("  %3d cores as %3d processes x %d threads: %.2f s (setup %.2f, realisations %.2f, messages %.3f); speed-up %.0f"
              % (cores, cores // threads, threads, total, setup, compute, comm, (setup + 10000 * per_realisation) / total))
# search 14: the serial part as the search measures it (stats.serial_seconds: small windows run on
# one thread by every process, stub generation), the rest spread over all workers; a window's
# ~2048 subtrees are uneven, so with many workers the largest one bounds the window.
serial = json.load(open(os.path.join(scratch, "search-1x1.json")))["stats"]["serial_seconds"]
parallel = t1 - serial
print("model, search --beams 14: serial %.2f s (the first levels: stub generation, small windows), parallel %.2f s (1 thread)" % (serial, parallel))
for cores in (64, 512):
    ideal = serial + parallel / cores
    uneven = serial + max(parallel / cores, 8 * parallel / 2048)
    print("  %3d cores: %.2f s if the subtrees spread evenly, %.2f s if the largest is 8x the mean; speed-up %.0f .. %.0f"
          % (cores, ideal, uneven, t1 / uneven, t1 / ideal))
# The issue's rank job: 7 beams with pinhole, 4 conditions, the best 20 verified with 10,000
# realisations (9.3 ms each, the issue's figure): 80 evaluations of 500 chunks of 20 realisations.
per7 = 9.3e-3
one = 80 * (setup + 10000 * per7)
print("model, rank verification of 20 7-beam layouts x 4 conditions x 10,000 realisations: %.0f s on 1 core, %.0f s on 2" % (one, one / 2))
for cores in (64, 512):
    t = 80 * (setup + math.ceil(500 / cores) * 20 * per7)
    print("  %3d cores: %.0f s (each evaluation %.2f s: setup %.2f + %d chunk(s) of %.2f s); speed-up %.0f"
          % (cores, t, t / 80, setup, math.ceil(500 / cores), 20 * per7, one / t))
EOF
