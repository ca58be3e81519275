#!/usr/bin/python3
"""Tests of scripts/pupilxt_plot.py and scripts/pupilxt_report.py on the hand-made fixtures.

Run: /usr/bin/python3 tests/python/test_plots.py
Most cases call the scripts' main() in-process (matplotlib's import is the slow part); a few run
the executables to pin the command line, the exit status and the one-line error.
"""
import contextlib
import copy
import html
import html.parser
import io
import json
import os
import re
import struct
import subprocess
import sys
import tempfile
import unittest
import xml.etree.ElementTree as ET

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SCRIPTS = os.path.join(ROOT, "scripts")
FIXTURES = os.path.join(ROOT, "tests", "fixtures")
PLOT = os.path.join(SCRIPTS, "pupilxt_plot.py")
REPORT = os.path.join(SCRIPTS, "pupilxt_report.py")
PYTHON = "/usr/bin/python3"
RANK_FIXTURE = os.path.join(FIXTURES, "rank-small.json")

sys.path.insert(0, SCRIPTS)
import pupilxt_plot as plot  # noqa: E402
import pupilxt_report as report  # noqa: E402


def fixture(name):
    return os.path.join(FIXTURES, name)


def load(name):
    with open(fixture(name), encoding="utf-8") as f:
        return json.load(f)


def png_size(path):
    """(width, height) from the IHDR chunk, which a PNG must start with."""
    with open(path, "rb") as f:
        head = f.read(24)
    assert head[:8] == b"\x89PNG\r\n\x1a\n" and head[12:16] == b"IHDR", "not a PNG"
    return struct.unpack(">II", head[16:24])


def run_main(module, argv):
    """module.main(argv) → (exit status, stderr text)."""
    err = io.StringIO()
    with contextlib.redirect_stderr(err):
        rc = module.main(argv)
    return rc, err.getvalue()


class TempDirCase(unittest.TestCase):
    def setUp(self):
        self._tmp = tempfile.TemporaryDirectory(prefix="pupilxt-plots-")
        self.tmp = self._tmp.name

    def tearDown(self):
        self._tmp.cleanup()

    def path(self, name):
        return os.path.join(self.tmp, name)

    def write_json(self, name, doc):
        with open(self.path(name), "w", encoding="utf-8") as f:
            json.dump(doc, f)
        return self.path(name)

    def leftovers(self):
        return [n for n in os.listdir(self.tmp) if n.startswith(".tmp-")]


class PlotKinds(TempDirCase):
    """Every kind on its fixtures writes a sane PNG and a well-formed SVG."""

    def cases(self):
        """(kind, inputs, options); the other layout input shapes are in Extraction."""
        reference = self.path("paper.csv")
        with open(reference, "w") as f:  # V per bin, empty cells as in the no-atmosphere files
            f.write("Spatial_frequency,Run_1,Run_2\n0,2,2\n1,0.1,\n2,0.01,0.02\n")
        return [
            ("layout", [fixture("evaluate-small.json")], []),
            ("layout", [fixture("rank-small.json")], ["--index", "1"]),
            ("layout", [os.path.join(ROOT, "layouts", "ogr-05.json")], ["--beta", "inf"]),
            ("curve", [fixture("simulate-small.json"), fixture("evaluate-small.json")],
             ["--reference", reference, "--title", "two inputs"]),
            ("evaluate", [fixture("evaluate-small.json")], []),
            ("evaluate", [fixture("rank-small.json")], ["--index", "2"]),
            ("rank", [fixture("rank-small.json")], []),
        ]

    def test_png_and_svg(self):
        svg_done = set()  # SVG once per kind: the drawing is shared, only the writer differs
        for k, (kind, inputs, extra) in enumerate(self.cases()):
            exts = ["png"] + (["svg"] if kind not in svg_done else [])
            svg_done.add(kind)
            for ext in exts:
                with self.subTest(kind=kind, inputs=inputs, extra=extra, ext=ext):
                    out = self.path(f"{kind}-{k}.{ext}")
                    rc, err = run_main(plot, [kind, *inputs, "-o", out, *extra])
                    self.assertEqual((rc, err), (0, ""))
                    self.assertGreater(os.path.getsize(out), 1000)
                    if ext == "png":
                        w, h = png_size(out)
                        self.assertTrue(600 <= w <= 4000 and 600 <= h <= 4000, (w, h))
                    else:
                        self.assertTrue(ET.parse(out).getroot().tag.endswith("svg"))
        self.assertEqual(self.leftovers(), [])

    def test_command_line(self):
        out = self.path("rank.png")
        proc = subprocess.run([PLOT, "rank", fixture("rank-small.json"), "-o", out],
                              capture_output=True, text=True, timeout=60)
        self.assertEqual((proc.returncode, proc.stderr), (0, ""))
        self.assertEqual(png_size(out), (1500, 900))  # 10 x 6 in at 150 dpi

    def test_log_axis_for_wide_ranges(self):
        doc = load("evaluate-small.json")
        last = doc["baselines"][-1]
        last["leak"]["dc"] = 0.0
        for t in last["leak"]["baselines"] + last["leak"]["mirrored"]:
            t["delta_v2"] *= 1e-4
        data = plot.extract_breakdown(doc)
        total = sum(data["sources"].values())
        self.assertTrue(plot.use_log(total))
        fig = plot.figure_evaluate(data)
        self.assertEqual(fig.axes[0].get_yscale(), "log")
        self.assertIn(b"<svg", plot.figure_bytes(fig, "svg"))


class Extraction(unittest.TestCase):
    """The numbers behind the pictures."""

    def test_breakdown_adds_up_to_the_leaks(self):
        doc = load("evaluate-small.json")
        data = plot.extract_breakdown(doc)
        stacked = sum(data["sources"].values())
        for k, b in enumerate(doc["baselines"]):
            leak = b["leak"]
            expected = (leak["dc"] + sum(t["delta_v2"] for t in leak["baselines"])
                        + sum(t["delta_v2"] for t in leak["mirrored"]))
            self.assertAlmostEqual(stacked[k], expected, places=12)
        self.assertLessEqual(len(data["sources"]), plot.INDIVIDUAL_NEIGHBOURS + 3)
        worst = doc["worst"]["beams"]
        self.assertEqual(data["labels"][data["worst_index"]].split(" ")[0],
                         f"{worst[0]}-{worst[1]}")

    def test_stack_bounds(self):
        import numpy as np
        parts = np.array([[1.0, 0.0], [9.0, 1e-3]])
        linear = plot.stack_bounds(parts, False, 0.0)
        self.assertEqual(list(linear[-1]), [10.0, 1e-3])
        log = plot.stack_bounds(parts, True, 1e-4)
        self.assertEqual(list(log[0]), [1e-4, 1e-4])
        np.testing.assert_allclose(log[-1], [10.0, 1e-3])
        np.testing.assert_allclose(log[1], [1e-4 * (10 / 1e-4) ** 0.1, 1e-4])

    def test_beta_envelope(self):
        self.assertEqual(plot.beta_of(None, 2.0), 2.0)
        self.assertEqual(plot.beta_of([{"beta": 2}, {"beta": 3}, {"beta": "inf"}], 2.0), 3.0)
        self.assertEqual(plot.beta_of([{"beta": "inf"}], 2.0), float("inf"))
        self.assertEqual(plot.extract_layout(load("rank-small.json"))["beta"], 3.0)

    def test_overlaps_are_merged(self):
        self.assertEqual(plot.overlaps((0, 4), [(1, 2), (1.5, 3), (5, 6), (-1, 0.5)]),
                         [(0, 0.5), (1, 3)])

    def test_inputs_of_every_shape(self):
        rank = load("rank-small.json")
        self.assertEqual(list(plot.extract_layout(rank)["positions"]),
                         rank["ranking"][0]["layout"]["positions"])
        self.assertEqual(list(plot.extract_layout(rank, 4)["positions"]),
                         rank["ranking"][4]["layout"]["positions"])
        search = {"layouts": [{"positions": [0, 1, 4, 9, 11]}, {"positions": [0, 2, 7, 8, 11]}]}
        self.assertEqual(list(plot.extract_layout(search, 1)["positions"]), [0, 2, 7, 8, 11])
        self.assertEqual(plot.extract_layout(search)["beta"], 2.0)  # no conditions: --beta
        bare = plot.extract_layout({"positions": [3, 0, 1]}, beta=float("inf"))
        self.assertEqual(list(bare["positions"]), [0, 1, 3])
        self.assertEqual(bare["beta"], float("inf"))
        curves = plot.extract_curves(load("evaluate-small.json"))
        self.assertEqual([c["label"] for c in curves],
                         ["ogr-04: MROI nominal", "ogr-04: MROI worst case"])
        sim = plot.extract_curves(load("simulate-small.json"))
        self.assertEqual(len(sim), 1)
        self.assertIn("β=2", sim[0]["label"])

    def test_reference_is_squared_and_averaged(self):
        with tempfile.NamedTemporaryFile("w", suffix=".csv", delete=False) as f:
            f.write("Spatial_frequency,Run_1,Run_2\n0,2,2\n1,0.1,0.3\n2,0.5,\n")
        try:
            ref = plot.read_reference(f.name)
        finally:
            os.unlink(f.name)
        self.assertEqual(list(ref["f"]), [0, 1, 2])
        self.assertAlmostEqual(ref["v2"][0], 4.0)
        self.assertAlmostEqual(ref["v2"][1], (0.01 + 0.09) / 2)
        self.assertAlmostEqual(ref["v2"][2], 0.25)


class Errors(TempDirCase):
    """Bad input: one line naming the file, exit 2, no output (old output left alone)."""

    def assert_error(self, argv, names, says, module=plot):
        out = argv[argv.index("-o") + 1]
        rc, err = run_main(module, argv)
        self.assertEqual(rc, 2)
        self.assertEqual(len(err.splitlines()), 1, err)
        self.assertIn(f"error: {names}: ", err)
        self.assertIn(says, err)
        self.assertFalse(os.path.exists(out) and os.path.getsize(out) == 0)
        self.assertEqual(self.leftovers(), [])
        return err

    def test_bad_inputs(self):
        bad = self.path("bad.json")
        with open(bad, "w") as f:
            f.write("{not json")
        no_pos = self.write_json("nopos.json", {"layout": {"name": "x"}})
        empty_rank = self.write_json("empty.json", {"ranking": []})
        sim = fixture("simulate-small.json")
        ev = fixture("evaluate-small.json")
        cases = [
            (["layout", self.path("missing.json")], self.path("missing.json"), "no such file"),
            (["layout", bad], bad, "not JSON"),
            (["evaluate", sim], sim, "no key 'baselines'"),
            (["rank", ev], ev, "no key 'all_candidates'"),
            (["layout", no_pos], no_pos, "no key 'positions'"),
            (["layout", empty_rank], empty_rank, "'ranking' is empty"),
            (["layout", fixture("rank-small.json"), "--index", "9"], fixture("rank-small.json"),
             "no index 9"),
            (["curve", ev, fixture("rank-small.json"), "--index", "3"],
             fixture("rank-small.json"), "no key 'curves'"),
            (["curve", sim, "--reference", self.path("none.csv")], self.path("none.csv"),
             "cannot read"),
        ]
        for argv, names, says in cases:
            with self.subTest(argv=argv):
                out = self.path("out.png")
                self.assert_error([*argv, "-o", out], names, says)
                self.assertFalse(os.path.exists(out))

    def test_bad_outputs(self):
        ev = fixture("evaluate-small.json")
        self.assert_error(["layout", ev, "-o", self.path("x.jpg")], self.path("x.jpg"),
                          "unsupported output extension")
        nowhere = os.path.join(self.tmp, "no", "such", "dir", "x.png")
        self.assert_error(["layout", ev, "-o", nowhere], nowhere, "cannot write")

    def test_failure_keeps_the_previous_output(self):
        out = self.path("keep.png")
        with open(out, "wb") as f:
            f.write(b"previous")
        run_main(plot, ["evaluate", fixture("simulate-small.json"), "-o", out])
        with open(out, "rb") as f:
            self.assertEqual(f.read(), b"previous")

    def test_command_line_error(self):
        sim = fixture("simulate-small.json")
        proc = subprocess.run([PYTHON, PLOT, "evaluate", sim, "-o", self.path("e.png")],
                              capture_output=True, text=True, timeout=60)
        self.assertEqual(proc.returncode, 2)
        self.assertEqual(proc.stderr, f"pupilxt plot: error: {sim}: no key 'baselines'\n")
        self.assertFalse(os.path.exists(self.path("e.png")))

    def test_report_errors(self):
        sim = fixture("simulate-small.json")
        self.assert_error([sim, "-o", self.path("r.html")], sim, "no key 'baselines'", report)
        broken = copy.deepcopy(load("rank-small.json"))
        del broken["ranking"][1]["worst"]
        path = self.write_json("broken.json", broken)
        self.assert_error([path, "-o", self.path("r.html")], path, "no key 'worst'", report)
        self.assertFalse(os.path.exists(self.path("r.html")))
        nowhere = os.path.join(self.tmp, "no", "r.html")
        self.assert_error([RANK_FIXTURE, "-o", nowhere], nowhere, "cannot write", report)

    def test_report_deep_nesting(self):
        # Issue #13: 100,000 nested lists gave a RecursionError traceback; now one line, status 2.
        path = self.path("deep.json")
        with open(path, "w", encoding="utf-8") as f:
            f.write("[" * 100000 + "]" * 100000)
        out = self.path("r.html")
        proc = subprocess.run([PYTHON, REPORT, path, "-o", out], capture_output=True, text=True, timeout=60)
        self.assertEqual(proc.returncode, 2)
        self.assertEqual(proc.stderr, f"pupilxt report: error: {path}: nested too deeply"
                                      " (a pupilxt JSON is a few levels deep)\n")
        self.assertFalse(os.path.exists(out))

    def test_plot_deep_nesting(self):
        # The plot script reads JSON the same way: one line, status 2, no picture.
        path = self.path("deep.json")
        with open(path, "w", encoding="utf-8") as f:
            f.write("{\"a\":" * 100000 + "1" + "}" * 100000)
        out = self.path("p.png")
        proc = subprocess.run([PYTHON, PLOT, "rank", path, "-o", out], capture_output=True, text=True, timeout=60)
        self.assertEqual(proc.returncode, 2)
        self.assertIn("nested too deeply", proc.stderr)
        self.assertEqual(len(proc.stderr.strip().splitlines()), 1)
        self.assertFalse(os.path.exists(out))


class HtmlChecker(html.parser.HTMLParser):
    """Balanced tags (void elements aside) and every src/href attribute."""

    VOID = {"meta", "img", "br", "hr", "link", "input", "col", "source", "wbr"}

    def __init__(self):
        super().__init__()
        self.stack, self.errors, self.refs = [], [], []

    def handle_starttag(self, tag, attrs):
        self.refs += [v for k, v in attrs if k in ("src", "href") and v is not None]
        if tag not in self.VOID:
            self.stack.append(tag)

    def handle_endtag(self, tag):
        if not self.stack or self.stack.pop() != tag:
            self.errors.append(f"unbalanced </{tag}> at {self.getpos()}")


class Report(TempDirCase):
    def make(self, source, *extra):
        out = self.path("report.html")
        rc, err = run_main(report, [source, "-o", out, *extra])
        self.assertEqual((rc, err), (0, ""))
        with open(out, encoding="utf-8") as f:
            return f.read()

    def check_page(self, page, rows, sections):
        self.assertTrue(page.startswith("<!DOCTYPE html>"))
        self.assertEqual(page.count('id="ranking"'), 1)
        self.assertEqual(len(re.findall(r'<tr class="candidate[ "]', page)), rows)
        self.assertEqual(page.count('<section class="layout"'), sections)
        checker = HtmlChecker()
        checker.feed(page)
        checker.close()
        self.assertEqual((checker.errors, checker.stack), ([], []))
        external = [r for r in checker.refs if not r.startswith("data:")]
        self.assertEqual(external, [])
        self.assertIsNone(re.search(r"""(src|href)\s*=\s*["']?\s*(https?:)?//""", page))
        self.assertNotIn("<link", page)

    def test_rank_report(self):
        page = self.make(fixture("rank-small.json"))  # default --top 3
        self.check_page(page, rows=5, sections=3)
        self.assertEqual(page.count('<tr class="candidate verified"'), 2)
        for text in ("MROI worst case", "curves-0123abcd.json", "0.2.0", "Query", "Conditions"):
            self.assertIn(text, page)
        # 1 rank overview + 3 layouts + 3 breakdowns + 2 curves (verified entries only).
        self.assertEqual(page.count('src="data:image/svg+xml;base64,'), 9)
        self.assertEqual(page.count("screened only"), 1)
        self.assertEqual(self.leftovers(), [])

    def test_input_text_is_escaped(self):
        # Issue #13: every string from the input (condition, layout and file names) is text.
        doc = copy.deepcopy(load("rank-small.json"))
        attack = "<img src=x onerror=alert(1)>"
        for condition in doc.get("conditions", []):
            condition["name"] = attack
        for entry in doc["ranking"]:
            entry["layout"]["name"] = attack
            if entry.get("worst"):
                entry["worst"]["condition_name"] = attack
        source = self.write_json("<b>name.json", doc)
        page = self.make(source)
        self.check_page(page, rows=5, sections=3)
        self.assertNotIn(attack, page)
        self.assertNotIn("<b>name", page)
        self.assertIn(html.escape(attack), page)
        self.assertIn(html.escape("<b>name.json"), page)

    def test_top_option(self):
        page = self.make(fixture("rank-small.json"), "--top", "0")
        self.check_page(page, rows=5, sections=0)

    def test_evaluate_report(self):
        page = self.make(fixture("evaluate-small.json"))
        self.check_page(page, rows=1, sections=1)
        self.assertIn("[0, 1, 4, 6]", page)

    def test_command_line(self):
        out = self.path("cli.html")
        proc = subprocess.run([REPORT, fixture("evaluate-small.json"), "-o", out, "--top", "0"],
                              capture_output=True, text=True, timeout=60)
        self.assertEqual((proc.returncode, proc.stderr), (0, ""))
        with open(out, encoding="utf-8") as f:
            self.check_page(f.read(), rows=1, sections=0)


if __name__ == "__main__":
    unittest.main(verbosity=2)
