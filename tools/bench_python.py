#!/usr/bin/python3
"""Overhead of the Python package against the CLI (issue 11): one paper-size 5-beam evaluate.

Runs the same evaluate twice, with the same threads, seed and sizes:

1. the CLI binary, ``pupilxt evaluate --layout 0,3,9,11,16 ... --quiet --json FILE`` (timed from
   the process start to its exit, so the program's start-up is counted);
2. ``pupilxt.evaluate`` in this process (timed around the call, the import not counted);

then prints both wall times and the overhead of the Python call in %, and checks that the two JSON
documents carry the same numbers (run-dependent figures such as timings left out). Exit status 1
when the numbers differ. Not a test (minutes at the paper's size): run it by hand.

    PYTHONPATH=build/python /usr/bin/python3 tools/bench_python.py --binary build/pupilxt \\
        [--realisations 10000] [--pupil-px 120] [--bins 20] [--threads 0] [--repeat 1]

Defaults: the MROI worst case (evaluate's default condition), 120 px pupil, 10,000 realisations in
20 bins, seed 1, all cores.
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

import pupilxt

# One definition of "the same numbers": the package tests' strip() (run-dependent figures such as
# timings and thread counts left out of the JSON comparison).
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests", "python"))
from test_package import strip  # noqa: E402

LAYOUT = "0,3,9,11,16"


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--binary", default=os.environ.get("PUPILXT_BINARY", "build/pupilxt"),
                        help="the pupilxt CLI (default: $PUPILXT_BINARY or build/pupilxt)")
    parser.add_argument("--pupil-px", type=int, default=120)
    parser.add_argument("--realisations", type=int, default=10000)
    parser.add_argument("--bins", type=int, default=20)
    parser.add_argument("--threads", type=int, default=0, help="0 = all cores (both runs get the same)")
    parser.add_argument("--repeat", type=int, default=1, help="runs of each; the best time is reported")
    arguments = parser.parse_args()

    sampling_flags = ["--pupil-px", str(arguments.pupil_px), "--realisations", str(arguments.realisations),
                      "--bins", str(arguments.bins), "--seed", "1", "--threads", str(arguments.threads)]
    sampling = pupilxt.Sampling(pupil_px=arguments.pupil_px, realisations=arguments.realisations,
                                bins=arguments.bins, seed=1, threads=arguments.threads)
    condition = pupilxt.Condition.mroi_worst_case()
    print("evaluate --layout %s, MROI worst case, %d px pupil, %d realisations in %d bins, threads %d"
          " (0 = all %d cores), best of %d" % (LAYOUT, arguments.pupil_px, arguments.realisations,
                                               arguments.bins, arguments.threads, os.cpu_count(),
                                               arguments.repeat), flush=True)

    cli_times, python_times = [], []
    with tempfile.TemporaryDirectory() as work:
        out = os.path.join(work, "cli.json")
        for _ in range(arguments.repeat):
            start = time.perf_counter()
            run = subprocess.run([arguments.binary, "evaluate", "--layout", LAYOUT, *sampling_flags,
                                  "--quiet", "--json", out], capture_output=True, text=True)
            cli_times.append(time.perf_counter() - start)
            if run.returncode != 0:
                sys.exit("bench_python: the CLI failed (%d): %s" % (run.returncode, run.stderr.strip()))
            print("  CLI    %.2f s" % cli_times[-1], flush=True)

            start = time.perf_counter()
            result = pupilxt.evaluate(LAYOUT, [condition], sampling)
            python_times.append(time.perf_counter() - start)
            print("  Python %.2f s" % python_times[-1], flush=True)
        with open(out) as handle:
            cli = json.load(handle)

    same = strip(result.to_json()) == strip(cli)
    cli_s, python_s = min(cli_times), min(python_times)
    print("CLI binary      : %.2f s" % cli_s)
    print("pupilxt.evaluate: %.2f s" % python_s)
    print("overhead        : %+.2f %%" % (100.0 * (python_s - cli_s) / cli_s))
    print("worst delta V^2 : %.6e" % result.worst["delta_v2"])
    print("numbers identical:", "yes" if same else "NO")
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
