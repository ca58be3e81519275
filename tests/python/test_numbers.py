#!/usr/bin/python3
"""Numbers do not move: a fixed set of pupilxt commands against JSON recorded before a refactor.

Run:    /usr/bin/python3 tests/python/test_numbers.py BINARY
Record: /usr/bin/python3 tests/python/test_numbers.py BINARY --record   (rewrites tests/golden/)

Every number of each recorded document must come back bit-identical (compared as the exact
decimal text nlohmann-json writes, which round-trips doubles). What is not a result is left out of
the comparison: the envelope (schema_version, program, the echoed query/options), timings,
thread counts, cache bookkeeping and file paths. A result key that disappears or appears is a
failure too, so a renamed result field has to be a deliberate, documented change of the golden
files.
"""
import json
import os
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
GOLDEN = os.path.join(ROOT, "tests", "golden")

SMALL = ["--pupil-px", "32", "--realisations", "40", "--bins", "4", "--seed", "7"]
# name -> arguments (the output goes to --json OUT). Small sizes: the whole set runs in seconds.
COMMANDS = {
    "search-8": ["search", "--beams", "8"],
    "search-6-gap": ["search", "--beams", "6", "--grid", "0.5", "--gap", "1", "--slack", "1"],
    "check-fourier": ["check", "--layout", "mroi-fourier", "--min-spacing", "2"],
    "conditions": ["conditions"],
    "simulate": ["simulate"] + SMALL,
    "simulate-pinhole": ["simulate", "--pinhole", "--beta", "inf"] + SMALL,
    "simulate-modes": ["simulate", "--remove-modes", "2..6", "--tiptilt", "0.5", "--alpha", "5"] + SMALL,
    "simulate-no-atmosphere": ["simulate", "--no-atmosphere", "--pupil-px", "32"],
    "evaluate-fourier-pinhole": ["evaluate", "--layout", "mroi-fourier", "--pinhole"] + SMALL,
    "evaluate-classical": ["evaluate", "--layout", "0,1,4,6", "--classical", "--beta", "inf", "--pupil-px", "32"],
    "evaluate-gaussian": ["evaluate", "--layout", "0,2,5", "--gaussian-beam", "0.8", "--pupil-px", "32"],
    "rank-small": ["rank", "--beams", "4", "--max-length", "12", "--verify", "2", "--no-cache"] + SMALL,
    # A validation tool beside the binary (a first argument validate_*): a resolved object's weighted
    # pinhole image, which no verb reaches (recorded before the pinhole's row-by-row terms).
    "object-pinhole": ["validate_object", "--pinhole", "--realisations", "24", "--bins", "4", "--pupil-px", "16"],
}

# Keys that describe the run, not its results (at any depth). "parameters" is simulate's echo of its
# options before the one envelope moved it into "query".
IGNORED_KEYS = {"schema_version", "program", "pupilxt_version", "query", "options", "parameters", "seconds", "serial_seconds", "timing",
                "threads", "threads_given", "processes", "cache_file", "from_cache", "search_seconds", "screening_seconds",
                "verification_seconds", "total_wall", "timing_s", "version", "command"}

# Result keys added since the recording, with why; any other new key fails.
ADDED_KEYS = {"remove_modes": "evaluate and rank conditions gained simulate's mode removal (null: none)",
              "tie": "rank's candidates report their tied group (#22 item 4)",
              "tied_candidates": "inside rank's tie", "decided_by": "inside rank's tie",
              "triangles": "evaluate's closure phases per triangle of beams (#23 items 1 and 5)",
              "closure_phase_bias_deg": "evaluate's worst triangle (#23)", "closure_phase_bias_stderr_deg": "the same",
              "triangle_beams": "the same", "triangle_condition": "the same",
              "metric": "rank's query: what the candidates are ranked by (#23 item 4)",
              "time_limit_hours": "the sampling's time limit (#21: a run's cost estimated before it starts)",
              "force": "the sampling's override of the memory and time limits (#21)",
              # #19: the given value beside the used one (0 = automatic), from the lowered plan.
              "image_grid_given": "simulate's grid and evaluate's simulation: the image grid as given (#19)",
              "propagation_grid_given": "the propagation grid as given (#19)",
              "pinhole_radius_given": "simulate's grid: the pinhole radius as given, lambda/d (#19)",
              "separation_given": "simulate's grid: the separation as given (#19)",
              "separation_used": "simulate's grid: the separation used (#19)",
              "separation_min": "simulate's grid: the separations accepted (#19)", "separation_max": "the same"}


def added(key):
    # A new result key is allowed when it, or any object it lies in, is listed (list indices aside).
    return any(part.split("[", 1)[0] in ADDED_KEYS for part in key.split("/"))


def flatten(value, path, out):
    if isinstance(value, dict):
        for key, item in value.items():
            if key in IGNORED_KEYS:
                continue
            flatten(item, path + "/" + key, out)
    elif isinstance(value, list):
        for i, item in enumerate(value):
            flatten(item, path + "[%d]" % i, out)
    else:
        out[path] = value


def load_exact(path):
    # Numbers as their exact text: "0.1" and "0.10000000000000002" differ.
    with open(path, encoding="utf-8") as f:
        return json.load(f, parse_float=lambda text: ("float", text), parse_int=lambda text: ("int", text))


def run(binary, name, arguments, out_path, env):
    if arguments[0].startswith("validate_"):
        command = [os.path.join(os.path.dirname(binary), arguments[0])] + arguments[1:] + ["--json", out_path]
    else:
        command = [binary] + arguments + ["--json", out_path]
        if arguments[0] not in ("search", "check", "conditions"):
            command.append("--quiet")
    done = subprocess.run(command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, env=env)
    if done.returncode != 0:
        raise SystemExit("%s: exit %d: %s" % (name, done.returncode, done.stderr.strip()))


def compare(name, expected_path, actual_path):
    expected, actual = {}, {}
    flatten(load_exact(expected_path), "", expected)
    flatten(load_exact(actual_path), "", actual)
    problems = []
    for key in sorted(set(expected) | set(actual)):
        if key not in actual:
            problems.append("%s: %s missing" % (name, key))
        elif key not in expected:
            if not added(key):
                problems.append("%s: %s is new" % (name, key))
        elif expected[key] != actual[key]:
            problems.append("%s: %s was %s, now %s" % (name, key, expected[key], actual[key]))
    return len(expected), problems


def main():
    if len(sys.argv) < 2:
        raise SystemExit("usage: test_numbers.py BINARY [--record]")
    binary = os.path.abspath(sys.argv[1])
    record = "--record" in sys.argv[2:]
    env = dict(os.environ, OMP_NUM_THREADS="2")
    os.makedirs(GOLDEN, exist_ok=True)
    all_problems, compared = [], 0
    with tempfile.TemporaryDirectory() as scratch:
        for name, arguments in COMMANDS.items():
            golden = os.path.join(GOLDEN, name + ".json")
            out = golden if record else os.path.join(scratch, name + ".json")
            run(binary, name, arguments, out, env)
            if not record:
                count, problems = compare(name, golden, out)
                compared += count
                all_problems += problems
    if record:
        print("recorded %d documents in %s" % (len(COMMANDS), GOLDEN))
        return 0
    for line in all_problems[:40]:
        print(line)
    if all_problems:
        print("FAILED: %d of %d numbers differ" % (len(all_problems), compared))
        return 1
    print("ok: %d numbers in %d documents bit-identical" % (compared, len(COMMANDS)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
