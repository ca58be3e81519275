#!/usr/bin/python3
"""Replays the hostile probe's findings of issues #13 and #21 against a pupilxt binary and tabulates them.

Run: /usr/bin/python3 tools/probe_findings.py BUILD/pupilxt

Each case is an input the probe found crashing, hanging, silently accepted, internal (exit 3),
leaving a partial output or clobbering a file. A case passes when pupilxt gives what it should: bad
input a one-line error with exit 2 (an output problem exit 4), a damaged cache entry a normal run,
and every file it must not write absent, every file it must not touch unchanged. Printed per
surface: inputs tried, clean, crash, hang, silent, internal, partial, clobbered, other (wrong).
"""
import json
import os
import stat
import subprocess
import sys
import tempfile

SMALL = ["--pupil-px", "16", "--realisations", "8", "--bins", "2", "--quiet"]


def in_folder(work):
    """path(name, text=None): the path of `name` in `work`, written with `text` when given."""
    def path(name, text=None):
        p = os.path.join(work, name)
        if text is not None:
            with open(p, "w") as f:
                f.write(text)
        return p
    return path


def cases(work):
    path = in_folder(work)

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


def shared_machine_cases(work):
    """Issue #21: outputs on a shared machine, all or none, and the one reader of input files.
    Each: (surface, arguments, expected exit, extra) with extra's env (added to the environment),
    shell (run as `sh -c SHELL BINARY ARGUMENTS...`), absent (files that must not exist after) and
    unchanged (files that must keep their bytes or kind)."""
    path = in_folder(work)

    fifo = path("fifo")
    os.mkfifo(fifo)
    to_null = path("to-null")
    os.symlink("/dev/null", to_null)
    folder = path("out-folder")
    os.makedirs(folder)
    a_file = path("plain-file", "x")
    victim = path("victim", "precious")
    svg = path("l.svg", '{"positions": [0, 2, 6]}')  # a layout JSON under the output's name
    html = path("r.html", "{}")
    catalogue = path("catalogue")
    os.makedirs(catalogue)
    keyed = os.path.join(catalogue, "mroi-fourier.json")
    with open(keyed, "w") as f:
        f.write('{"name": "FOURIER", "instrument": "MROI", "reference": "r", "units": "beam diameters", '
                '"positions": [0, 2, 6]}')
    two = path("two.json", '[{"name": "a", "alpha": 2}, {"name": "b", "alpha": 3}]')
    images = path("images")
    os.makedirs(images)
    path(os.path.join("images", "condition-1"), "x")
    twice = path("twice.json", '{"pupil_px": 16, "pupil_px": 24}')
    s_json, x = path("s.json"), path("X")
    plant = 'for n in 0 1 2 3; do ln -s victim o.json.tmp.$$.$n; done; exec "$0" "$@"'
    return [
        ("symlinks", ["simulate", "--json", "o.json"] + SMALL, 0, {"shell": plant, "unchanged": [victim]}),
        ("devices", ["simulate", "--json", to_null] + SMALL, 2, {"unchanged": [to_null, "/dev/null"]}),
        ("devices", ["simulate", "--json", fifo] + SMALL, 2, {"unchanged": [fifo]}),
        ("devices", ["simulate", "--csv", folder] + SMALL, 2, {"unchanged": [folder]}),
        ("devices", ["simulate", "--save-images", fifo] + SMALL, 2, {"unchanged": [fifo]}),
        ("same file", ["plot", "layout", svg, "-o", svg], 2, {"unchanged": [svg]}),
        ("same file", ["report", html, "-o", html], 2, {"unchanged": [html]}),
        ("same file", ["check", "--layout", "mroi-fourier", "--json", keyed], 2,
         {"env": {"PUPILXT_LAYOUTS": catalogue}, "unchanged": [keyed]}),
        ("same file", ["evaluate", "--layout", "0,2,5", "--checkpoint", x, "--json", x + ".c0"] + SMALL, 2,
         {"absent": [x + ".c0"]}),
        ("all or none", ["simulate", "--json", s_json, "--csv", folder] + SMALL, 2, {"absent": [s_json]}),
        ("all or none", ["simulate", "--json", s_json, "--paper-csv", folder] + SMALL, 2, {"absent": [s_json]}),
        ("all or none", ["simulate", "--json", s_json, "--save-images", a_file] + SMALL, 2, {"absent": [s_json]}),
        ("all or none", ["assign", "--layout", "0,2,5", "--array", "mroi", "--target", "point", "--json", s_json,
                         "--oifits", folder] + SMALL, 2, {"absent": [s_json]}),
        ("all or none", ["evaluate", "--layout", "0,2,5", "--conditions", two, "--json", s_json, "--save-images",
                         images] + SMALL, 4, {"absent": [s_json, os.path.join(images, "condition-0")]}),
        ("reader", ["simulate", "--config", "/dev/zero"] + SMALL, 2, {}),
        ("reader", ["simulate", "--config", fifo] + SMALL, 2, {}),
        ("reader", ["simulate", "--config", twice] + SMALL, 2, {}),
        ("reader", ["simulate", "--checkpoint", fifo] + SMALL, 2, {"unchanged": [fifo]}),
        ("reader", ["evaluate", "--layout", "0,2,5", "--conditions", fifo] + SMALL, 2, {}),
        ("reader", ["rank", "--candidates", "/dev/zero"] + SMALL, 2, {}),
        ("reader", ["assign", "--layout", "0,2,5", "--array", "mroi", "--target", fifo] + SMALL, 2, {}),
        ("reader", ["assign", "--layout", "0,2,5", "--array", "mroi", "--target", "point", "--calibrator-conditions",
                    "/dev/zero"] + SMALL, 2, {}),
        ("reader", ["report", "/dev/zero", "-o", path("z.html")], 2, {}),
        ("reader", ["plot", "layout", fifo, "-o", path("z.svg")], 2, {}),
        ("internal", ["rank", "--beams", "3", "--max-length", "6", "--verify", "1", "--cache",
                      os.path.join(work, "cache-\udcff"), "--json", path("r.json")] + SMALL, 0, {}),
    ]


def cost_cases(work):
    """Issue #21 item 5: in-range inputs whose cost had no bound. Each is refused at once with one
    line (exit 5: beyond the memory limit; exit 2: beyond a stated limit) instead of running for
    minutes into gigabytes; the same extra dictionary as shared_machine_cases."""
    path = in_folder(work)
    wide = path("wide.json", json.dumps({"positions": [i * i + i for i in range(400)]}))
    thousand = ",".join("%.4f" % (1.0 + i * 0.001) for i in range(1000))
    pinhole = ["simulate", "--pupil-px", "8", "--realisations", "8", "--bins", "2", "--threads", "1", "--quiet",
               "--pinhole", "--pinhole-radius", "10"]
    return [
        # a listing of ~a million layouts: refused once it passes the memory limit (one rule)
        ("costs", ["search", "--beams", "4", "--max-length", "300", "--memory-limit", "0.02", "--quiet"], 5, {}),
        ("costs", ["rank", "--beams", "4", "--max-length", "300", "--memory-limit", "0.15"] + SMALL, 5, {}),
        # the pinhole's chirp-z workspaces: 7.2 GB measured where 4.19 GiB was estimated
        ("costs", pinhole + ["--memory-limit", "5"], 5, {}),
        ("costs", ["assign", "--layout", "0,2,5", "--array", "mroi", "--target", "point", "--hour-angles",
                   "-12:12:1000", "--wavelengths", thousand] + SMALL, 2, {}),
        ("costs", ["plot", "layout", wide, "-o", path("wide.svg")], 2, {"absent": [path("wide.svg")]}),
    ]


def silent_cases(work):
    """Issue #21 items 8 to 10: inputs that were accepted silently (or with a misleading message):
    each is now one line, exit 2 (exit 4 for an output that cannot be written)."""
    path = in_folder(work)
    twice = path("twice.json", '["0,3,7", "0,4,9", "0,3,7"]')
    legs = path("legs.json", '{"legs": [{"beam_diameter_m": 0.1, "length_per_beam_m": [10, 20], "lenght": 3}]}')
    nan = path("nan.json", '{"positions": [0, NaN, 3]}')
    text = path("text.json", '{"positions": [0, "2", 3]}')
    physical = '{"legs": [{"beam_diameter_m": 0.095, "length_per_beam_m": [100, 50, 20]}]}'
    both = path("both.json", '{"physical": %s, "alpha": 5}' % physical)
    envelope = path("envelope.json", '[{"physical": %s, "deltas": [0.1, 0.2, 0.3]}]' % physical)
    return [
        ("silent", ["evaluate", "--layout", "0,2,5", "--config", both] + SMALL, 2, {}),
        ("silent", ["evaluate", "--layout", "0,2,5", "--conditions", envelope] + SMALL, 2, {}),
        ("silent", ["conditions", "--wavelength", "0x10"], 2, {}),
        ("silent", ["conditions", "--r0", "-0.1"], 2, {}),
        ("silent", ["conditions", "--r0", "nan"], 2, {}),
        ("silent", ["conditions", "--config", legs], 2, {}),
        ("silent", ["conditions", "--telescope-diameter", "1e-300"], 2, {}),
        ("silent", ["simulate", "--pinhole-radius", "2"] + SMALL, 2, {}),
        ("silent", ["evaluate", "--layout", "0,2,5", "--deltas", "0.1,0.2,0.3", "--delta", "0.5"] + SMALL, 2, {}),
        ("silent", ["evaluate", "--layout", "0,2,5", "--deltas", "0.1,0.2,0.3", "--gamma", "2"] + SMALL, 2, {}),
        ("silent", ["rank", "--beams", "3", "--max-length", "6", "--metric", "bias"] + SMALL, 2, {}),
        ("silent", ["rank", "--beams", "3", "--max-length", "6", "--no-cache", "--cache", path("c")] + SMALL, 2, {}),
        ("silent", ["rank", "--candidates", twice, "--no-cache"] + SMALL, 2, {}),
        ("silent", ["search", "--beams", "3", "--threads", "100000", "--quiet"], 2, {}),
        ("silent", ["check", "--layout", "0,2,6,"], 2, {}),
        ("silent", ["search", "--beams", "4"], 4, {"shell": 'exec "$0" "$@" > /dev/full'}),
        ("silent", ["plot", "layout", nan, "-o", path("n.svg")], 2, {"absent": [path("n.svg")]}),
        ("silent", ["plot", "layout", text, "-o", path("t.svg")], 2, {"absent": [path("t.svg")]}),
        ("silent", ["plot", "layout", text, "--index", "-1", "-o", path("i.svg")], 2, {"absent": [path("i.svg")]}),
        ("silent", ["plot", "layout", text, "-o", os.path.join(work, "no", "x.svg")], 4, {}),
        ("silent", ["report", nan, "-o", os.path.join(work, "no", "x.html")], 4, {}),
    ]


def kind_and_bytes(path):
    """What a file is (and holds, for a regular one): compared before and after a case."""
    if os.path.islink(path):
        return ("link", os.readlink(path))
    mode = os.stat(path).st_mode
    if stat.S_ISREG(mode):
        with open(path, "rb") as f:
            return ("file", f.read())
    return ("other", stat.S_IFMT(mode))


def run_case(binary, arguments, expected, extra, work):
    """The row a case adds to: clean, crash, hang, silent, internal, partial, clobbered or other."""
    command = [binary] + arguments
    if "shell" in extra:
        command = ["sh", "-c", extra["shell"]] + command
    env = dict(os.environ, **extra.get("env", {}))
    before = {p: kind_and_bytes(p) for p in extra.get("unchanged", [])}
    try:
        done = subprocess.run(command, capture_output=True, timeout=60, cwd=work, env=env)
    except subprocess.TimeoutExpired:
        return "hang", "hang"
    stderr = done.stderr.decode("utf-8", "replace")
    lines = [l for l in stderr.strip().splitlines() if l]
    if done.returncode < 0 or done.returncode >= 128:
        return "crash", "signal %d" % done.returncode
    if any(kind_and_bytes(p) != k for p, k in before.items()):
        return "clobbered", "changed %s" % [p for p, k in before.items() if kind_and_bytes(p) != k]
    if any(os.path.lexists(p) for p in extra.get("absent", [])):
        return "partial", "wrote %s" % [p for p in extra["absent"] if os.path.lexists(p)]
    if done.returncode == expected and (expected in (0, 1) or len(lines) == 1):
        return "clean", None
    if done.returncode == 0:
        return "silent", "accepted"
    if done.returncode == 3:
        return "internal", "exit 3: %s" % " | ".join(lines)[:200]
    return "other", "exit %d: %s" % (done.returncode, " | ".join(lines)[:200])


def main():
    if len(sys.argv) != 2:
        raise SystemExit("usage: probe_findings.py BINARY")
    binary = os.path.abspath(sys.argv[1])
    table = {}
    failures = []
    columns = ("tried", "clean", "crash", "hang", "silent", "internal", "partial", "clobbered", "other")
    with tempfile.TemporaryDirectory() as work:
        everything = ([case + ({},) for case in cases(work)] + shared_machine_cases(work) + cost_cases(work) +
                      silent_cases(work))
        for surface, arguments, expected, extra in everything:
            row = table.setdefault(surface, dict.fromkeys(columns, 0))
            row["tried"] += 1
            outcome, why = run_case(binary, [os.fsencode(a) for a in arguments], expected, extra, work)
            row[outcome] += 1
            if why:
                failures.append((arguments, why))
    print("%-12s" % "surface" + "".join("%10s" % c for c in columns))
    for surface, row in table.items():
        print("%-12s" % surface + "".join("%10d" % row[c] for c in columns))
    for arguments, why in failures:
        print("FAILED: %s: %s" % (" ".join(a[:60] for a in arguments), why))
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
