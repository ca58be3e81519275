#!/usr/bin/python3
"""Replays the hostile probe's findings of issue #13 against a pupilxt binary and tabulates them.

Run: /usr/bin/python3 tools/probe_findings.py BUILD/pupilxt

Each case is an input the probe found crashing, hanging, silently accepted, internal (exit 3) or
leaving a partial output. A case passes when pupilxt gives what it should: bad input a one-line
error with exit 2 (an output problem exit 4), a damaged cache entry a normal run. Printed per
surface: inputs tried, clean errors, crashes, hangs, silent acceptances, other failures.
"""
import json
import os
import subprocess
import sys
import tempfile

SMALL = ["--pupil-px", "16", "--realisations", "8", "--bins", "2", "--quiet"]


def cases(work):
    def path(name, text=None):
        p = os.path.join(work, name)
        if text is not None:
            with open(p, "w") as f:
                f.write(text)
        return p

    cfg = path("c.json", '{"pupil_px": 16}')
    lay = path("l.json", '{"positions": [0, 1, 3]}')
    cand = path("cand.json", '["0,1,3"]')
    huge = path("huge.json", json.dumps({"positions": [0, 1e300]}))
    tiny_grid = path("tiny.json", json.dumps({"positions": [0, 1], "grid": 1e-300}))
    many = path("many.json", json.dumps({"positions": list(range(0, 5000 * 3, 3))}))
    deep = path("deep.json", "[" * 100000 + "]" * 100000)
    empty_conditions = path("empty.json", "{}")
    big_int = path("bigint.json", '{"pupil_px": 4294967328}')
    inf_alpha = path("inf.json", '{"alpha": 1e999}')
    os.makedirs(os.path.join(work, "a-folder"), exist_ok=True)
    a_file = path("a-file", "x")
    long_list = ",".join(str(i * i) for i in range(60))
    return [
        # surface, arguments, expected exit, what must not happen
        ("flags", ["simulate", "--alpha", ""] + SMALL, 2),
        ("flags", ["simulate", "--beta", ""] + SMALL, 2),
        ("flags", ["simulate", "--seed", "-1"] + SMALL, 2),
        ("flags", ["simulate", "--remove-modes", "3..5x"] + SMALL, 2),
        ("flags", ["simulate", "--json", ""] + SMALL, 2),
        ("flags", ["evaluate", "--layout", "0,1,3", "--deltas", "0.1,0.2,0.3,"] + SMALL, 2),
        ("flags", ["evaluate", "--layout", "0,1,3", "--gaussian-beam", "-1"] + SMALL, 2),
        ("flags", ["evaluate", "--layout", "0,1,3", "--gaussian-beam", "0"] + SMALL, 2),
        ("flags", ["conditions", "--paths", "1,2,"], 2),
        ("flags", ["conditions", "--paths", ""], 2),
        ("flags", ["simulate", "--threads", "-1"] + SMALL, 2),
        ("config", ["simulate", "--config", big_int, "--quiet"], 2),
        ("config", ["simulate", "--config", inf_alpha, "--quiet"], 2),
        ("config", ["simulate", "--config", os.path.join(work, "a-folder"), "--quiet"], 2),
        ("conditions", ["evaluate", "--layout", "0,1,3", "--conditions", empty_conditions] + SMALL, 2),
        ("layout", ["evaluate", "--layout", "0,1,3,"] + SMALL, 2),
        ("layout", ["check", "--layout", "0,900000000000000000", "--grid", "0.01"], 2),
        ("layout", ["evaluate", "--layout", "0,70000000"] + SMALL, 2),
        ("layout", ["check", "--layout", long_list], 1),  # a long list is read as a list (redundant: exit 1)
        ("layout", ["check", "--layout", "x" * 300], 2),
        ("layout", ["check", "--layout", huge], 2),
        ("layout", ["check", "--layout", tiny_grid], 2),
        ("layout", ["check", "--layout", many], 2),
        ("layout", ["evaluate", "--layout", "0,3,9", "--image-grid", "64"] + SMALL, 2),
        ("outputs", ["simulate", "--config", cfg, "--json", cfg, "--quiet"], 2),
        ("outputs", ["simulate", "--checkpoint", cfg, "--json", cfg, "--quiet"], 2),
        ("outputs", ["evaluate", "--layout", lay, "--json", lay] + SMALL, 2),
        ("outputs", ["rank", "--candidates", cand, "--json", cand] + SMALL, 2),
        ("outputs", ["simulate", "--json", path("o.json"), "--csv", path("o.json")] + SMALL, 2),
        ("outputs", ["simulate", "--json", path("p.json"), "--csv", os.path.join(work, "no", "x.csv")] + SMALL, 4),
        ("outputs", ["rank", "--beams", "3", "--max-length", "8", "--cache", a_file] + SMALL, 2),
        ("report", ["report", deep, "-o", path("r.html")], 2),
        ("report", ["plot", "rank", deep, "-o", path("r.png")], 2),
    ]


def main():
    if len(sys.argv) != 2:
        raise SystemExit("usage: probe_findings.py BINARY")
    binary = os.path.abspath(sys.argv[1])
    table = {}
    failures = []
    with tempfile.TemporaryDirectory() as work:
        for surface, arguments, expected in cases(work):
            row = table.setdefault(surface, {"tried": 0, "clean": 0, "crash": 0, "hang": 0, "silent": 0, "other": 0})
            row["tried"] += 1
            try:
                done = subprocess.run([binary] + arguments, capture_output=True, text=True, timeout=60, cwd=work)
            except subprocess.TimeoutExpired:
                row["hang"] += 1
                failures.append((arguments, "hang"))
                continue
            lines = [l for l in done.stderr.strip().splitlines() if l]
            if done.returncode < 0 or done.returncode >= 128:
                row["crash"] += 1
                failures.append((arguments, "signal %d" % done.returncode))
            elif done.returncode == expected and (expected in (0, 1) or len(lines) == 1):
                row["clean"] += 1
            elif done.returncode == 0:
                row["silent"] += 1
                failures.append((arguments, "accepted"))
            else:
                row["other"] += 1
                failures.append((arguments, "exit %d: %s" % (done.returncode, " | ".join(lines)[:200])))
    print("%-11s %6s %6s %6s %6s %7s %6s" % ("surface", "tried", "clean", "crash", "hang", "silent", "other"))
    for surface, row in table.items():
        print("%-11s %6d %6d %6d %6d %7d %6d" % (surface, row["tried"], row["clean"], row["crash"], row["hang"],
                                                   row["silent"], row["other"]))
    for arguments, why in failures:
        print("FAILED: %s: %s" % (" ".join(a[:60] for a in arguments), why))
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
