#!/usr/bin/python3
"""The floors of docs/architecture.md, checked against the code: every module of src/ (and its
public header include/pupilxt/<module>.hpp) includes only its own module and modules of lower
floors, so the data flows one way and no arrow runs back up.

Run: /usr/bin/python3 tools/check_floors.py [SOURCE_DIR]   (ctest `floors`)

The floors are read from the table in docs/architecture.md (its first two columns: the floor's
number and its modules), so the table is the one statement of them. Exit 1, listing every
include that runs up (or sideways into another module of the same floor, which the table must
then order), and every module of src/ the table does not name.
"""
import os
import re
import sys

# Modules of one floor that may use each other, in this order (a later one uses an earlier one):
# the verbs build on one another (assign on evaluate, rank on both, check on search, schema on
# every options table), the descriptions
# too (sky on layout and conditions, catalogue on layout), the optics (combination on fft and
# propagation; detector on atmosphere's seeded streams), the ground (fields on io).
WITHIN_FLOOR = [
    ["search", "check", "simulate", "evaluate", "assign", "rank", "schema"],
    ["images", "oifits"],
    ["fft", "atmosphere", "propagation", "combination", "detector"],
    ["layout", "sampling", "conditions", "resources", "catalogue", "sky"],
    ["io", "fields", "cluster"],
]


def floors(root):
    table = {}
    with open(os.path.join(root, "docs", "architecture.md"), encoding="utf-8") as f:
        for line in f:
            m = re.match(r"^\| (\d+) [^|]*\| ([^|]*)\|", line)
            if m:
                for name in re.findall(r"`([a-z_]+)/?`", m.group(2)):
                    table[name] = int(m.group(1))
    return table


def order_within(module):
    for group in WITHIN_FLOOR:
        if module in group:
            return group.index(module)
    return None


def includes(path):
    with open(path, encoding="utf-8", errors="replace") as f:
        for number, line in enumerate(f, 1):
            m = re.match(r'\s*#\s*include\s+"([^"]+)"', line)
            if m:
                yield number, m.group(1)


def included_module(name):
    if name.startswith("pupilxt/"):
        return os.path.splitext(name[len("pupilxt/"):])[0]
    return name.split("/")[0] if "/" in name else None


def main():
    root = os.path.abspath(sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), ".."))
    table = floors(root)
    problems = []
    files = []
    for module in sorted(os.listdir(os.path.join(root, "src"))):
        folder = os.path.join(root, "src", module)
        if not os.path.isdir(folder):
            continue
        if module not in table:
            problems.append("src/%s: a module the floors table of docs/architecture.md does not name" % module)
            continue
        files += [(module, os.path.join(folder, f)) for f in sorted(os.listdir(folder)) if f.endswith((".cpp", ".hpp"))]
        header = os.path.join(root, "include", "pupilxt", module + ".hpp")
        if os.path.exists(header):
            files.append((module, header))
    for module, path in files:
        for number, name in includes(path):
            used = included_module(name)
            if used is None or used == module or used in ("version",):
                continue
            if used not in table:
                problems.append("%s:%d: includes %s, of no module in the floors table" % (os.path.relpath(path, root), number, name))
                continue
            up = table[used] > table[module]
            sideways = table[used] == table[module] and not (
                order_within(used) is not None and order_within(module) is not None and order_within(used) < order_within(module))
            if up or sideways:
                problems.append("%s:%d: %s (floor %d) includes %s (floor %d)%s" % (
                    os.path.relpath(path, root), number, module, table[module], name, table[used],
                    " above it" if up else ", beside it out of the stated order"))
    for p in problems:
        print(p)
    print("floors: %d files, %d modules, %d problems" % (len(files), len(set(m for m, _ in files)), len(problems)))
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
