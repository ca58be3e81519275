"""The Python package against the command line: the same numbers for the same seed and sizes, the
same one-line errors, numpy arrays, units in help(), Ctrl-C. Run by ctest (python_package) with
PYTHONPATH=<build>/python and PUPILXT_BINARY=<build>/pupilxt."""
import json
import math
import os
import pydoc
import signal
import subprocess
import sys
import threading
import time
import warnings

import numpy as np
import pytest

import pupilxt

BINARY = os.environ.get("PUPILXT_BINARY", "")
needs_binary = pytest.mark.skipif(not os.path.isfile(BINARY), reason="PUPILXT_BINARY not set")

# Run-dependent figures (wall time, machine threads) left out of the comparisons.
VOLATILE = {"seconds", "timing", "timing_s", "stats", "threads", "memory_limit_gib", "wall_seconds"}


def strip(document):
    if isinstance(document, dict):
        return {k: strip(v) for k, v in document.items() if k not in VOLATILE and not k.endswith("_seconds")}
    if isinstance(document, list):
        return [strip(v) for v in document]
    return document


def cli_json(tmp_path, *arguments):
    out = tmp_path / "out.json"
    run = subprocess.run([BINARY, *arguments, "--json", str(out)], capture_output=True, text=True)
    assert run.returncode in (0, 1), run.stderr
    with open(out) as handle:
        return json.load(handle)


def cli_error(*arguments):
    run = subprocess.run([BINARY, *arguments], capture_output=True, text=True)
    assert run.returncode == 2, (run.returncode, run.stdout, run.stderr)
    line = run.stderr.strip().splitlines()[-1]
    for prefix in ("pupilxt: ", "error: "):  # the CLI's framing around the library's message
        line = line[len(prefix):] if line.startswith(prefix) else line
    return line


def test_imports_with_version():
    assert pupilxt.__version__.count(".") == 2
    assert callable(pupilxt.search) and callable(pupilxt.evaluate)


@needs_binary
def test_search_matches_cli(tmp_path):
    result = pupilxt.search(8)
    assert result.optimal_length == 34 and result.proven
    layout = result.layouts[0]
    assert isinstance(layout, pupilxt.Layout)
    assert isinstance(layout.positions, np.ndarray) and layout.positions.dtype == np.float64
    assert layout.length == 34 and layout.min_gap >= 1 and len(layout.baselines) == 28
    assert strip(result.to_json()) == strip(cli_json(tmp_path, "search", "--beams", "8", "--quiet"))


# OEIS A003022 (optimal Golomb ruler lengths) and A036501 (optimal rulers up to mirror image) for
# n = 2..10, as in tests/test_search.cpp (kOptimalLength, kOptimalCount).
OPTIMAL_LENGTH = {2: 1, 3: 3, 4: 6, 5: 11, 6: 17, 7: 25, 8: 34, 9: 44, 10: 55}
OPTIMAL_COUNT = {2: 1, 3: 1, 4: 1, 5: 2, 6: 4, 7: 5, 8: 1, 9: 1, 10: 1}


@pytest.mark.parametrize("beams", sorted(OPTIMAL_LENGTH))
def test_optimal_golomb_rulers(beams):
    result = pupilxt.search(beams)
    assert result.proven and not result.truncated_by_limit
    assert result.optimal_length == OPTIMAL_LENGTH[beams]
    assert len(result.layouts) == OPTIMAL_COUNT[beams]  # one per mirror pair
    seen = set()
    for layout in result.layouts:
        positions = tuple(layout.positions)
        assert len(positions) == beams and layout.length == OPTIMAL_LENGTH[beams] and layout.non_redundant
        mirror = tuple(OPTIMAL_LENGTH[beams] - p for p in reversed(positions))
        assert positions not in seen and mirror not in seen
        seen.add(positions)


def test_search_constraints():
    # 5 beams, every baseline at least 2 beam diameters: length 14 (the OGR-5, length 11, has a
    # baseline of 1), three layouts up to mirror image (a brute force over the 5-mark rulers agrees).
    result = pupilxt.search(5, min_baseline=2)
    assert result.proven and result.optimal_length == 14
    assert sorted(tuple(l.positions) for l in result.layouts) == [
        (0, 2, 6, 9, 14), (0, 2, 6, 11, 14), (0, 3, 8, 10, 14)]
    assert all(l.min_baseline >= 2 for l in result.layouts)
    assert len(pupilxt.search(5, grid="0.5", min_spacing=2).layouts) >= 1


@needs_binary
def test_check_matches_cli(tmp_path):
    result = pupilxt.check("0,2,6")
    assert result.satisfied and result.optimal_length == 3
    assert strip(result.to_json()) == strip(cli_json(tmp_path, "check", "--layout", "0,2,6"))
    assert not pupilxt.check([0, 1, 2]).satisfied
    assert strip(pupilxt.check(pupilxt.layout("0,1,2")).to_json()) == strip(
        cli_json(tmp_path, "check", "--layout", "0,1,2"))


def test_catalogue_and_layouts():
    keys = [entry["key"] for entry in pupilxt.catalogue()]
    assert "mroi-fourier" in keys and "vlti-matisse" in keys
    fourier = pupilxt.layout("mroi-fourier")
    assert fourier.name == "mroi-fourier"
    np.testing.assert_array_equal(fourier.positions, [0, 2, 6])
    assert pupilxt.Layout([0, 1.5, 4]).grid == 0.5
    assert pupilxt.Layout(np.array([0, 3, 9, 11, 16])).length == 16
    assert pupilxt.Layout("0,2,6") == fourier


def small_sampling(pupil_px):
    return pupilxt.Sampling(pupil_px=pupil_px, realisations=8, bins=2)


@needs_binary
def test_simulate_matches_cli(tmp_path):
    result = pupilxt.simulate(pupilxt.Condition.paper_two_beam(), small_sampling(24))
    for name in ("spatial_frequency", "v2", "v2_stderr", "v2_bins"):
        assert isinstance(getattr(result, name), np.ndarray), name
    assert result.v2_bins.shape == (2, result.v2.size)
    cli = cli_json(tmp_path, "simulate", "--pupil-px", "24", "--realisations", "8", "--bins", "2", "--quiet")
    assert strip(result.to_json()) == strip(cli)
    # The arrays are the document's numbers, bit for bit.
    mine = result.to_json()
    for key, value in mine.items():
        if isinstance(value, list) and value and isinstance(value[0], float):
            assert value == cli[key], key
    found = [k for k in cli if k in ("v2", "spatial_frequency")]
    for key in found:
        np.testing.assert_array_equal(getattr(result, key), np.array(cli[key]))


@needs_binary
def test_evaluate_matches_cli(tmp_path):
    result = pupilxt.evaluate("mroi-fourier", pupilxt.Condition.mroi_worst_case(), small_sampling(16))
    assert isinstance(result.delta_v2, np.ndarray) and result.delta_v2.size == 3
    np.testing.assert_array_equal(result.spatial_frequency, [2, 4, 6])
    assert result.worst["delta_v2"] == result.delta_v2.max()
    cli = cli_json(tmp_path, "evaluate", "--layout", "mroi-fourier", "--pupil-px", "16",
                   "--realisations", "8", "--bins", "2", "--quiet")
    assert strip(result.to_json()) == strip(cli)


@needs_binary
def test_rank_matches_cli(tmp_path):
    names = ["0,3,7", "0,2,7", "mroi-fourier", "0,2,9"]  # each layout once (mroi-fourier is 0,2,6)
    candidates = tmp_path / "candidates.json"
    candidates.write_text(json.dumps(names))
    small = ["--pupil-px", "16", "--realisations", "8", "--bins", "2", "--no-cache", "--verify", "1", "--quiet"]
    result = pupilxt.rank(candidates=names, sampling=small_sampling(16), verify=1, cache=False)
    cli = cli_json(tmp_path, "rank", "--candidates", str(candidates), *small)
    assert strip(result.to_json()) == strip(cli)
    assert [c.rank for c in result.all] == sorted(c.rank for c in result.all)
    assert result.pareto and result.ranking[0].verified
    searched = pupilxt.rank(beams=4, sampling=small_sampling(16), verify=1, cache=False)
    assert strip(searched.to_json()) == strip(cli_json(tmp_path, "rank", "--beams", "4", *small))


# A resolved target on CHARA with MIRC-X's layout at a tiny size, as tests/test_cli_assign.cpp runs it.
TINY = ["--pupil-px", "24", "--realisations", "100", "--bins", "4", "--quiet"]
OBSERVATION = ["--array", "chara", "--target", "ud:2", "--declination", "30", "--hour-angles", "-2:2:3"]
ASSIGN = ["assign", "--layout", "chara-mirc-x"]
TARGET = {"model": "ud:2", "declination_deg": 30, "hour_angle_min_h": -2, "hour_angle_max_h": 2, "hour_angles": 3}


def tiny_sampling():
    return pupilxt.Sampling(pupil_px=24, realisations=100, bins=4)


@needs_binary
def test_assign_matches_cli(tmp_path):
    result = pupilxt.assign("chara-mirc-x", "chara", TARGET, sampling=tiny_sampling())
    cli = cli_json(tmp_path, "assign", "--layout", "chara-mirc-x", *OBSERVATION, *TINY)
    mine = result.to_json()
    for part in ("best", "worst", "ranking"):
        assert mine[part] == cli[part], part
    assert strip(mine) == strip(cli)
    assert (result.method, result.permutations, result.scored) == ("exhaustive", 720, 720)
    assert result.best_telescopes == cli["best"]["telescopes"]
    assert result.worst_telescopes == cli["worst"]["telescopes"]
    assert result.best_worst_error == cli["best"]["worst_error"] <= result.worst_worst_error
    np.testing.assert_array_equal(result.hour_angles_h, cli["hour_angles_h"])
    assert "S1" in result.brief_report()
    # CHARA gives light paths: each beam's delta is its telescope's (#22), in assign and in
    # calibrate() alike (the same stacked curves), and per position in both when asked.
    assert mine["telescope_paths"]["model"] == "per_telescope"
    again = pupilxt.calibrate(result.evaluations[0], "chara", TARGET, telescopes=result.best_telescopes)
    assert again["worst_error"] == mine["best"]["worst_error"]
    assert again["snapshots"] == mine["best"]["snapshots"]
    # The same telescopes' paths, listed by position (calibrate) or in the array's order (assign).
    def by_station(paths):
        return [{t["station"]: t for t in s["telescopes"]} for s in paths["snapshots"]]
    assert by_station(again["telescope_paths"]) == by_station(mine["telescope_paths"])
    assert again["telescope_paths"]["engine_runs"] == mine["telescope_paths"]["engine_runs"] == 3
    plain = cli_json(tmp_path, "assign", "--layout", "chara-mirc-x", "--delta-model", "per_position", *OBSERVATION, *TINY)
    python_plain = pupilxt.assign("chara-mirc-x", "chara", TARGET, sampling=tiny_sampling(),
                                  paths={"delta_model": "per_position"})
    assert strip(python_plain.to_json()) == strip(plain)
    again = pupilxt.calibrate(result.evaluations[0], "chara", TARGET, telescopes=plain["best"]["telescopes"],
                              paths={"delta_model": "per_position"})
    assert again["worst_error"] == plain["best"]["worst_error"]
    assert again["snapshots"] == plain["best"]["snapshots"]


@needs_binary
def test_assign_calibrator_alpha_factor_matches_cli(tmp_path):
    result = pupilxt.assign("chara-mirc-x", "chara", "ud:2", calibrator="ud:0.5", calibrator_alpha_factor=1.2,
                            metric="relative", top=3, sampling=tiny_sampling())
    cli = cli_json(tmp_path, "assign", "--layout", "chara-mirc-x", "--array", "chara", "--target", "ud:2",
                   "--calibrator", "ud:0.5", "--calibrator-alpha-factor", "1.2", "--metric", "relative",
                   "--top", "3", *TINY)
    assert strip(result.to_json()) == strip(cli)
    assert len(cli["ranking"]) == 3 and cli["query"]["calibrator_conditions"]


@needs_binary
def test_calibrate_matches_cli_evaluate(tmp_path):
    # closure_terms: what evaluate --array computes for the calibrated closure phases.
    evaluation = pupilxt.evaluate("chara-mirc-x", sampling=tiny_sampling(), closure_terms=True)
    calibrated = pupilxt.calibrate(evaluation, "chara", TARGET)
    cli = cli_json(tmp_path, "evaluate", "--layout", "chara-mirc-x", *OBSERVATION, *TINY)
    arrays = calibrated.pop("closure_phases")   # the document's triangles as numpy arrays
    assert calibrated["telescope_paths"]["model"] == "per_telescope"   # CHARA's light paths
    assert strip(calibrated) == strip(cli["calibrated"])
    assert list(arrays["closure_phase_error_deg"][:, 0]) == [
        s["triangles"][0]["closure_phase_error_deg"] for s in cli["calibrated"]["snapshots"]]
    assert calibrated["telescopes"] == ["S1", "S2", "E1", "E2", "W1", "W2"]  # the default, k on position k
    reordered = pupilxt.calibrate(evaluation, "chara", TARGET, telescopes="W2,W1,E2,E1,S2,S1")
    cli = cli_json(tmp_path, "evaluate", "--layout", "chara-mirc-x", *OBSERVATION,
                   "--telescopes", "W2,W1,E2,E1,S2,S1", *TINY)
    reordered.pop("closure_phases")
    assert strip(reordered) == strip(cli["calibrated"])


# Run in the installed copy: every file Python opens (imports included, through the "open" audit
# event) and every file mapped into the process must lie outside the build and source trees.
INSTALLED_CHECK = r"""
import os, sys
build, source, site = sys.argv[1:4]
opened = []
sys.addaudithook(lambda event, args: opened.append(str(args[0])) if event == "open" and args
                 and isinstance(args[0], (str, bytes, os.PathLike)) else None)
import numpy as np
import pupilxt
assert pupilxt.__file__.startswith(site), pupilxt.__file__
assert pupilxt._pupilxt.__file__.startswith(site), pupilxt._pupilxt.__file__
assert os.environ["PUPILXT_LAYOUTS"].startswith(site), os.environ["PUPILXT_LAYOUTS"]
assert not any(p.startswith(build) for p in sys.path), sys.path
result = pupilxt.search(5)
fourier = pupilxt.layout("mroi-fourier")
run = pupilxt.evaluate(fourier, pupilxt.Condition.mroi_worst_case(),
                       pupilxt.Sampling(pupil_px=16, realisations=8, bins=2, threads=1))
assert run.delta_v2.shape == (3,) and np.all(np.isfinite(run.delta_v2))
with open("/proc/self/maps") as maps:
    mapped = [line.split()[-1] for line in maps if "/" in line]
leaked = [p for p in opened + mapped if p.startswith(build + os.sep) or p.startswith(source + os.sep)]
assert not leaked, leaked
print(result.optimal_length, list(fourier.positions), len(pupilxt.catalogue()) > 0)
"""


@pytest.mark.skipif(not os.environ.get("PUPILXT_BUILD_DIR"), reason="PUPILXT_BUILD_DIR not set")
def test_installed_package_works_with_build_tree_out_of_reach(tmp_path):
    # cmake --install into a temporary prefix, then move the prefix (a relocated install) and run
    # the copy with a PYTHONPATH of the moved prefix only, from a folder outside both trees. The
    # build tree is not renamed (the python_example test may be using it at the same time): the
    # child proves it never opened or mapped a file of the build or source tree instead.
    build = os.path.realpath(os.environ["PUPILXT_BUILD_DIR"])
    source = os.path.realpath(os.path.join(os.path.dirname(__file__), "..", ".."))
    cmake = os.environ.get("CMAKE", "cmake")
    run = subprocess.run([cmake, "--install", build, "--prefix", str(tmp_path / "installed")],
                         capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    moved = tmp_path / "moved"
    os.rename(tmp_path / "installed", moved)
    site = os.path.realpath(moved / "lib" / f"python{sys.version_info[0]}.{sys.version_info[1]}" / "dist-packages")
    assert os.path.isfile(os.path.join(site, "pupilxt", "__init__.py"))
    assert os.path.isfile(os.path.join(site, "pupilxt", "layouts", "mroi-fourier.json"))
    env = {k: v for k, v in os.environ.items() if not k.startswith("PUPILXT_") and k != "PYTHONPATH"}
    env["PYTHONPATH"] = site
    (tmp_path / "elsewhere").mkdir()
    run = subprocess.run(["/usr/bin/python3", "-c", INSTALLED_CHECK, build, source, site],
                         capture_output=True, text=True, env=env, cwd=str(tmp_path / "elsewhere"),
                         timeout=120)
    assert run.returncode == 0, run.stderr
    assert run.stdout.split() == ["11.0", "[0.0,", "2.0,", "6.0]", "True"]


def test_conditions_and_sampling():
    assert math.isinf(pupilxt.Condition(beta="inf").beta)
    assert math.isinf(pupilxt.Condition(beta=float("inf")).beta)
    condition = pupilxt.Condition(alpha=1.5, pinhole=True, pinhole_radius=2, remove_modes=[2, 3])
    assert (condition.alpha, condition.pinhole, condition.remove_modes_first) == (1.5, True, 2)
    worst = pupilxt.Condition.mroi_worst_case()
    assert (worst.alpha, worst.beta, worst.delta, worst.gamma) == (3.14, 2.0, 0.446, 1.29)
    assert pupilxt.Sampling().threads == 0 and pupilxt.Sampling(seed=7).seed == 7


@needs_binary
def test_physical_conditions_match_cli(tmp_path):
    physical = {"telescope_diameter_m": 1.4, "r0_at_500nm_m": 0.103, "wavelength_um": 2.4,
                "zenith_angle_deg": 60, "seeing_factor": 1.0,
                "legs": [{"beam_diameter_m": 0.095, "length_per_beam_m": [560.8, 260.3]},
                         {"beam_diameter_m": 0.013, "length_per_beam_m": [14.19]}]}
    config = tmp_path / "physical.json"
    config.write_text(json.dumps(physical))
    cli = cli_json(tmp_path, "conditions", "--config", str(config))
    assert strip(pupilxt.physical_to_dimensionless(**physical)) == strip(cli)
    condition = pupilxt.conditions_from_physical(**physical)
    assert condition.alpha == cli["dimensionless"]["alpha"]
    assert condition.deltas == cli["dimensionless"]["deltas"]


def key_spelling(message):
    """The error with its field spelled as a key: the CLI names a flag (--pupil-px), Python the
    keyword (pupil_px); the problem and the accepted range are the library's, word for word."""
    field, _, rest = message.partition(": ")
    return field.lstrip("-").replace("-", "_") + ": " + rest


@needs_binary
@pytest.mark.parametrize("cli, call", [
    (["simulate", "--alpha", "30"], lambda: pupilxt.simulate(pupilxt.Condition(alpha=30))),
    (["search", "--beams", "1"], lambda: pupilxt.search(1)),
    (["search", "--beams", "5", "--grid", "0"], lambda: pupilxt.search(5, grid=0)),
    (["search", "--beams", "5", "--gap", "0.5"], lambda: pupilxt.search(5, gap=0.5)),
    (["search", "--beams", "5", "--grid", "abc"], lambda: pupilxt.search(5, grid="abc")),
    (["check", "--layout", "no-such-layout"], lambda: pupilxt.check("no-such-layout")),
    (["search", "--beams", "5", "--max-length", "5"], lambda: pupilxt.search(5, max_length=5)),
    (["search", "--beams", "5", "--min-spacing", "0.3"], lambda: pupilxt.search(5, min_spacing=0.3)),
    (["simulate", "--beta", "0.5"], lambda: pupilxt.Condition(beta=0.5)),
    (["simulate", "--delta", "2"], lambda: pupilxt.Condition(delta=2)),
    (["simulate", "--tiptilt", "2"], lambda: pupilxt.Condition(tiptilt=2)),
    (["simulate", "--pinhole", "--pinhole-radius", "20"], lambda: pupilxt.Condition(pinhole=True, pinhole_radius=20)),
    (["simulate", "--realisations", "10", "--bins", "3"], lambda: pupilxt.Sampling(realisations=10, bins=3)),
    (["evaluate", "--layout", "0,2,4"], lambda: pupilxt.evaluate(pupilxt.Layout([0, 2, 4]))),
    (["rank", "--beams", "4", "--top", "0"], lambda: pupilxt.rank(beams=4, top=0)),
    # Observations: checked before any simulation, named by the CLI's flags.
    (ASSIGN + OBSERVATION + ["--telescopes", "S1,S2,E1,E2,W1,X9"],
     lambda: pupilxt.assign("chara-mirc-x", "chara", TARGET, telescopes=["S1", "S2", "E1", "E2", "W1", "X9"])),
    (ASSIGN + OBSERVATION + ["--telescopes", "S1,S2,E1,E2,W1"],
     lambda: pupilxt.assign("chara-mirc-x", "chara", TARGET, telescopes="S1,S2,E1,E2,W1")),
    (ASSIGN + ["--array", "chara", "--target", "ud:x"], lambda: pupilxt.assign("chara-mirc-x", "chara", "ud:x")),
    (ASSIGN + ["--array", "vlt", "--target", "ud:2"], lambda: pupilxt.assign("chara-mirc-x", "vlt", "ud:2")),
    (ASSIGN + ["--array", "chara", "--target", "ud:2", "--declination", "-80"],
     lambda: pupilxt.assign("chara-mirc-x", "chara", {"model": "ud:2", "declination_deg": -80})),
    (ASSIGN + ["--array", "chara", "--target", "point", "--metric", "bias"],
     lambda: pupilxt.assign("chara-mirc-x", "chara", "point", metric="bias")),
    (ASSIGN + ["--array", "chara", "--target", "ud:2", "--calibrator-alpha-factor", "20"],
     lambda: pupilxt.assign("chara-mirc-x", "chara", "ud:2", calibrator_alpha_factor=20)),
    (["evaluate", "--layout", "chara-mirc-x", "--array", "chara", "--target", "ud:2", "--telescopes", "S1,S2,X9"],
     lambda: pupilxt.calibrate(pupilxt.evaluate("chara-mirc-x", sampling=small_sampling(16)), "chara", "ud:2",
                               telescopes=["S1", "S2", "X9"])),
])
def test_bad_values_raise_value_error_with_cli_message(cli, call):
    message = cli_error(*cli)
    with pytest.raises(ValueError) as caught:
        call()
    assert key_spelling(str(caught.value)) == key_spelling(message)
    assert "\n" not in str(caught.value)


def test_more_bad_values():
    with pytest.raises(ValueError, match="beta"):
        pupilxt.Condition(beta=0.5)
    with pytest.raises(ValueError, match="bins"):
        pupilxt.Sampling(realisations=10, bins=3)
    with pytest.raises(ValueError, match="no_such_key"):
        pupilxt.Condition(no_such_key=1)
    with pytest.raises(ValueError, match="mode"):
        pupilxt.Condition(mode="laser")
    redundant = pupilxt.Layout([0, 2, 4])  # a Layout may be redundant; evaluate refuses it
    with pytest.raises(ValueError, match="--layout|layout"):
        pupilxt.evaluate(redundant, sampling=small_sampling(16))
    with pytest.raises(ValueError, match="delta"):
        pupilxt.Condition(delta=2)
    # Python names the key (config files too); the CLI names its flag ("--pupil-px: 4 is out of range").
    with pytest.raises(ValueError, match="^pupil_px: 4 is out of range"):
        pupilxt.Sampling(pupil_px=4)
    # The CLI's own parser words a bad --optimum choice differently ("sometimes not in
    # {auto,always,never} (see --help)"), so only the keyword is compared here: Python names the key.
    with pytest.raises(ValueError, match="^optimum: "):
        pupilxt.check("0,1,4", optimum="sometimes")


def test_wrong_types_raise_type_error():
    with pytest.raises(TypeError):
        pupilxt.search("eight")
    with pytest.raises(TypeError):
        pupilxt.search(5, grid=[1])
    with pytest.raises(TypeError):
        pupilxt.simulate("not a condition")
    with pytest.raises(TypeError):
        pupilxt.Sampling(pupil_px="many")
    with pytest.raises(TypeError):
        pupilxt.Layout([0, "x", 3])
    with pytest.raises(TypeError):
        pupilxt.assign("chara-mirc-x", "chara", "ud:2", telescopes=["S1", 2])
    with pytest.raises(TypeError):
        pupilxt.assign("chara-mirc-x", "chara", 2.0)


def test_flags_are_bools():
    # A flag is True or False (numpy's bools too); a string, an int or a Quantity is a TypeError
    # naming the keyword, never a truth value (astropy warns that a Quantity's is ambiguous).
    small = small_sampling(16)
    for keyword, value in (("curves", "no"), ("closure_terms", 1), ("progress", "yes")):
        with pytest.raises(TypeError, match="^%s: expected True" % keyword):
            pupilxt.evaluate("0,2,6", sampling=small, **{keyword: value})
    with pytest.raises(TypeError, match="^progress: "):
        pupilxt.simulate(sampling=small, progress=[1])
    try:
        import astropy.units as u
    except ImportError:
        u = None
    if u is not None:
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            with pytest.raises(TypeError, match="^curves: "):
                pupilxt.evaluate("0,2,6", sampling=small, curves=1 * u.m)
    result = pupilxt.evaluate("0,2,6", sampling=small, curves=np.bool_(False), progress=np.bool_(False))
    assert all(len(curve["v2"]) == 0 for curve in result.curves)


def test_help_states_units():
    text = pydoc.render_doc(pupilxt, renderer=pydoc.plaintext)
    for phrase in ("beam diameters", "lambda/d", "telescope diameter"):
        assert phrase in text, phrase
    assert "beam diameters" in pupilxt.search.__doc__ and "default" in pupilxt.simulate.__doc__
    assert "lambda/d" in pupilxt.Condition.__doc__ and "pupil_px=120" in pupilxt.Sampling.__doc__


def test_progress_callable_and_ctrl_c():
    seen = []
    pupilxt.simulate(sampling=small_sampling(16), progress=lambda what, done, total: seen.append((done, total)))
    assert seen and seen[-1] == (8, 8)
    long_run = pupilxt.Sampling(pupil_px=32, realisations=1000000, bins=10)  # minutes: never done in 1 s
    sent = []

    def interrupt():
        sent.append(time.monotonic())
        os.kill(os.getpid(), signal.SIGINT)

    timer = threading.Timer(1.0, interrupt)  # after the engine is set up
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        pupilxt.simulate(sampling=long_run)
    stopped = time.monotonic()
    timer.join()
    # The library stops at its next chunk (4,000 realisations: about 2 s on two idle cores), not at
    # the run's end (1e6 realisations: about 8 minutes); the bound leaves room for a loaded machine.
    assert sent and stopped - sent[0] < 60.0, stopped - sent[0]


# OIFITS from Python (#20 item 6): the file of the CLI's --oifits for the same run, row for row.
OIFITS_TARGET = dict(TARGET, right_ascension_h=5.5)


def oifits_tables(path):
    fits = pytest.importorskip("astropy.io.fits")
    tables = {}
    with fits.open(path) as hdus:
        for hdu in hdus:
            header = [(k, v) for k, v in hdu.header.items() if k not in ("DATE", "CHECKSUM", "DATASUM")]
            name = hdu.name + ":" + str(hdu.header.get("INSNAME", ""))
            rows = None if hdu.data is None else [tuple(np.asarray(v).tolist() for v in row) for row in hdu.data]
            tables[name] = (header, rows)
    return tables


@needs_binary
def test_write_oifits_matches_cli(tmp_path):
    cli_assign = tmp_path / "cli-assign.fits"
    cli_json(tmp_path, *ASSIGN, *OBSERVATION, "--ra", "5.5", "--date", "2027-03-01", "--resolution", "100",
             "--oifits", str(cli_assign), *TINY)
    result = pupilxt.assign("chara-mirc-x", "chara", OIFITS_TARGET, sampling=tiny_sampling())
    mine = tmp_path / "assign.fits"
    result.write_oifits(mine, date="2027-03-01", resolution=100)
    expected = oifits_tables(cli_assign)
    assert oifits_tables(mine) == expected and "OI_VIS2:PUPILXT" in expected and "OI_VIS2:PUPILXT_TRUE" in expected
    assert len(expected["OI_VIS2:PUPILXT"][1]) == 15 * 3  # 15 baselines x 3 hour angles
    # The right ascension given here instead of in the target: the same file.
    again = tmp_path / "again.fits"
    pupilxt.assign("chara-mirc-x", "chara", TARGET, sampling=tiny_sampling()).write_oifits(
        again, date="2027-03-01", right_ascension_h=5.5, resolution=100)
    assert oifits_tables(again) == expected
    # evaluate --oifits: telescope k on position k, from the evaluation.
    cli_evaluate = tmp_path / "cli-evaluate.fits"
    cli_json(tmp_path, "evaluate", "--layout", "chara-mirc-x", *OBSERVATION, "--ra", "5.5", "--oifits",
             str(cli_evaluate), *TINY)
    evaluation = pupilxt.evaluate("chara-mirc-x", sampling=tiny_sampling(), closure_terms=True)
    mine = tmp_path / "evaluate.fits"
    evaluation.write_oifits(str(mine), "chara", OIFITS_TARGET)
    assert oifits_tables(mine) == oifits_tables(cli_evaluate)


def test_write_oifits_refuses_unstated_coordinates_and_bad_values(tmp_path):
    sampling = pupilxt.Sampling(pupil_px=16, realisations=8, bins=2)
    result = pupilxt.assign("0,2,6", "chara", "ud:1", telescopes="S1,E1,W1", sampling=sampling)
    out = tmp_path / "x.fits"
    with pytest.raises(ValueError, match="write_oifits: needs the target's coordinates"):
        result.write_oifits(out)
    with pytest.raises(ValueError, match="write_oifits: needs the target's declination"):
        result.write_oifits(out, right_ascension_h=3)
    stated = pupilxt.assign("0,2,6", "chara", {"model": "ud:1", "declination_deg": 20}, telescopes="S1,E1,W1",
                            sampling=sampling)
    with pytest.raises(ValueError, match="write_oifits: needs the target's right ascension"):
        stated.write_oifits(out)
    for keywords, field in ((dict(right_ascension_h=24), "right_ascension_h"), (dict(date="2027-02-29"), "date"),
                            (dict(resolution=0), "resolution"), (dict(right_ascension_h=1, date="x"), "date")):
        with pytest.raises(ValueError, match=field):
            stated.write_oifits(out, **keywords)
    with pytest.raises(TypeError):
        stated.write_oifits(out, right_ascension_h="noon")
    assert not out.exists()
    with pytest.raises(OSError):
        stated.write_oifits(tmp_path / "missing" / "x.fits", right_ascension_h=1)
    stated.write_oifits(out, right_ascension_h=1)
    evaluation = pupilxt.evaluate("0,2,6", sampling=sampling)
    with pytest.raises(ValueError, match="write_oifits: needs the target's right ascension"):
        evaluation.write_oifits(out, "chara", {"model": "ud:1", "declination_deg": 20}, telescopes="S1,E1,W1")
    copied = tmp_path / "copied.fits"
    import pickle
    pickle.loads(pickle.dumps(stated)).write_oifits(copied, right_ascension_h=1)
    assert oifits_tables(copied) == oifits_tables(out)
