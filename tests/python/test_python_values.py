"""Python objects behave like Python objects (issue #20): every argument converts or refuses
cleanly (numpy scalars and arrays of any dtype, 0-d included, astropy Quantities in the parameter's
unit, computed reals within 1e-9 of a grid multiple), keyword-only arguments, pickling, deepcopy,
==, hash and reprs that show the values. Each interpreter crash the issue lists runs in a
subprocess, so a segfault fails its test instead of the whole run."""
import copy
import json
import math
import os
import pickle
import subprocess
import sys

import numpy as np
import pytest

import pupilxt

try:
    import astropy.units as u
except ImportError:
    u = None
needs_astropy = pytest.mark.skipif(u is None, reason="astropy not installed")

# The crashes of issue #20 (segfault, exit 139, or SystemError), each as the statement that crashed.
CRASHES = [
    "pupilxt.Condition(deltas=np.array([0.4, 0.3, 0.4]))",
    "pupilxt.Condition(beta=np.array(2.0))",
    "pupilxt.Condition(remove_modes=np.array([2, 3]))",
    "pupilxt.conditions_from_physical(legs=[{'beam_diameter_m': 0.02, "
    "'length_per_beam_m': np.array([1.0, 2.0, 3.0])}])",
    "pupilxt.Condition(beta=2 * u.one)",
    "pupilxt.conditions_from_physical(telescope_diameter_m=1.4 * u.m, legs=[{'beam_diameter_m': 0.02, "
    "'length_per_beam_m': [1.0, 2.0, 3.0]}])",
    "pupilxt.search(6, min_spacing=2 * u.one)",
]


@pytest.mark.parametrize("statement", CRASHES)
def test_former_crash_runs_cleanly(statement):
    if "u." in statement and u is None:
        pytest.skip("astropy not installed")
    code = f"import numpy as np, pupilxt\ntry:\n    import astropy.units as u\nexcept ImportError:\n    pass\n" \
           f"print(repr({statement}))"
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=os.environ)
    assert run.returncode == 0, (run.returncode, run.stderr[-2000:])


def test_numpy_arrays_and_scalars_are_their_values():
    assert pupilxt.Condition(deltas=np.array([0.4, 0.3, 0.4])).deltas == [0.4, 0.3, 0.4]
    assert pupilxt.Condition(beta=np.array(2.0)).beta == 2.0
    assert pupilxt.Condition(beta=np.float32(2.5)).beta == 2.5
    assert pupilxt.Condition(alpha=np.int8(3)).alpha == 3.0
    condition = pupilxt.Condition(remove_modes=np.array([2, 3]))
    assert (condition.remove_modes_first, condition.remove_modes_last) == (2, 3)
    assert pupilxt.Sampling(pupil_px=np.int64(16), realisations=np.uint16(8), bins=np.int32(2)).pupil_px == 16
    assert pupilxt.Layout(np.array([0, 2, 6])) == pupilxt.Layout([0, 2, 6])
    assert pupilxt.search(np.int64(5)).optimal_length == 11


def test_nan_and_non_integers_are_refused_with_the_field():
    with pytest.raises(ValueError, match="alpha"):
        pupilxt.Condition(alpha=float("nan"))
    with pytest.raises((ValueError, TypeError), match="pupil_px"):
        pupilxt.Sampling(pupil_px=16.5)
    with pytest.raises(TypeError, match="min_spacing|--min-spacing"):
        pupilxt.search(5, min_spacing=np.array([1, 2]))


def test_huge_integers_are_value_errors():
    for field, value in [("seed", 2 ** 64), ("realisations", 2 ** 70), ("pupil_px", 2 ** 63)]:
        with pytest.raises(ValueError, match=field):
            pupilxt.Sampling(**{field: value})
    assert pupilxt.Sampling(seed=2 ** 64 - 1).seed == 2 ** 64 - 1


@needs_astropy
def test_quantities_in_the_parameters_unit():
    assert pupilxt.Condition(beta=2 * u.one).beta == 2.0
    metres = pupilxt.conditions_from_physical(telescope_diameter_m=1.4 * u.m, legs=LEGS)
    centimetres = pupilxt.conditions_from_physical(telescope_diameter_m=140 * u.cm, legs=LEGS)
    # The same condition to rounding (140 cm is 1.4000000000000001 m).
    assert metres.alpha == pytest.approx(centimetres.alpha, rel=1e-14) and metres.deltas == centimetres.deltas
    micrometres = pupilxt.conditions_from_physical(wavelength_um=2.2 * u.um, legs=LEGS)
    nanometres = pupilxt.conditions_from_physical(wavelength_um=2200 * u.nm, legs=LEGS)
    assert micrometres.alpha == pytest.approx(nanometres.alpha, rel=1e-14)
    assert micrometres.deltas == pytest.approx(nanometres.deltas, rel=1e-14)
    assert metres == pupilxt.conditions_from_physical(telescope_diameter_m=1.4, legs=LEGS)
    with pytest.raises(u.UnitConversionError, match="telescope_diameter_m"):
        pupilxt.conditions_from_physical(telescope_diameter_m=1.4 * u.s, legs=LEGS)
    with pytest.raises(u.UnitConversionError, match="beta"):
        pupilxt.Condition(beta=2 * u.m)
    assert pupilxt.search(6, min_spacing=2 * u.one).optimal_length == pupilxt.search(6, min_spacing=2).optimal_length


LEGS = [{"beam_diameter_m": 0.02, "length_per_beam_m": [1.0, 2.0, 3.0]}]


def test_computed_reals_within_1e_9_of_the_grid():
    assert pupilxt.search(5, grid=0.1, min_spacing=0.1 + 0.2, limit=1).optimal_length == \
        pupilxt.search(5, grid="0.1", min_spacing="0.3", limit=1).optimal_length
    assert pupilxt.Layout([0, 0.1 + 0.2, 1]) == pupilxt.Layout("0,0.3,1")
    assert pupilxt.Layout([0, 0.1 + 0.2, 1]).marks == [0, 3, 10]
    with pytest.raises(ValueError, match="min-spacing|min_spacing"):
        pupilxt.search(5, grid=0.1, min_spacing=0.3 + 1e-6)


def test_keyword_only_after_the_natural_argument():
    with pytest.raises(TypeError):
        pupilxt.search(6, 2)
    with pytest.raises(TypeError):
        pupilxt.check("0,2,6", 1)
    with pytest.raises(TypeError):
        pupilxt.Layout([0, 2, 6], 1)


VALUES = [
    pupilxt.Condition(),
    pupilxt.Condition.mroi_worst_case(),
    pupilxt.Condition(mode="classical", alpha=5, deltas=[0.1, 0.2, 0.3, 0.4, 0.5, 0.6], pinhole=True),
    pupilxt.Condition(remove_modes=[2, 3], beta="inf", name="x"),
    pupilxt.Sampling(),
    pupilxt.Sampling(pupil_px=16, realisations=8, bins=2, seed=2 ** 64 - 1, threads=3),
    pupilxt.Layout([0, 2, 6]),
    pupilxt.Layout([0, 0.5, 2.5], grid=0.5),
    pupilxt.layout("mroi-fourier"),
]


@pytest.mark.parametrize("value", VALUES, ids=repr)
def test_pickle_deepcopy_equality_hash(value):
    for copied in (pickle.loads(pickle.dumps(value)), copy.deepcopy(value), copy.copy(value)):
        assert copied == value and hash(copied) == hash(value)
        assert repr(copied) == repr(value)
        assert type(copied) is type(value)


def test_equality_is_by_value():
    assert pupilxt.Condition.mroi_worst_case() == pupilxt.Condition.mroi_worst_case()
    assert pupilxt.Condition(alpha=3) != pupilxt.Condition(alpha=4)
    assert pupilxt.Sampling(seed=2) != pupilxt.Sampling(seed=3)
    assert len({pupilxt.Layout([0, 2, 6]), pupilxt.Layout([0, 2, 6]), pupilxt.Layout([0, 1, 3])}) == 2


def test_a_mutated_preset_is_no_longer_labelled_by_its_name():
    # Issue #21 item 9: the preset's name describes the preset only.
    worst = pupilxt.Condition.mroi_worst_case()
    assert worst.label() == "MROI worst case"
    worst.alpha = 5.0
    assert worst.label().startswith("atmosphere alpha 5 beta 2")
    assert worst.to_json()["name"] == worst.label()
    worst.alpha = 3.14
    assert worst.label() == "MROI worst case"


def test_reprs_show_the_values_and_rebuild():
    condition = pupilxt.Condition(alpha=3.14, beta=2, deltas=[0.4, 0.3])
    text = repr(condition)
    assert text.startswith("pupilxt.Condition(") and "alpha=3.14" in text and "beta=2.0" in text
    assert eval(text, {"pupilxt": pupilxt, "inf": float("inf")}) == condition
    sampling = pupilxt.Sampling(pupil_px=24)
    assert eval(repr(sampling), {"pupilxt": pupilxt}) == sampling
    layout = pupilxt.layout("mroi-fourier")
    assert repr(layout) == "pupilxt.Layout([0, 2, 6], grid=1, name='mroi-fourier')"
    assert repr(pupilxt.Layout([0, 0.5, 2.5])) == "pupilxt.Layout([0, 0.5, 2.5], grid=0.5)"


def test_condition_json_round_trip_for_any_beam_count():
    six = pupilxt.Condition(deltas=[0.1, 0.2, 0.3, 0.4, 0.5, 0.6])
    rebuilt = pupilxt.Condition(**six.to_json())
    assert rebuilt.deltas == six.deltas


def test_threads_follow_omp_num_threads():
    code = "import pupilxt; print(pupilxt.search(7).threads)"
    for threads in ("1", "2"):
        env = dict(os.environ, OMP_NUM_THREADS=threads)
        run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
        assert run.returncode == 0, run.stderr
        assert run.stdout.strip() == threads


TINY = pupilxt.Sampling(pupil_px=16, realisations=8, bins=2)


def test_result_arrays_are_read_only_views_and_tables():
    evaluation = pupilxt.evaluate("0,2,6", sampling=TINY)
    curve = evaluation.curves[0]
    assert isinstance(curve["v2"], np.ndarray) and not curve["v2"].flags.writeable
    assert curve["v2"].base is not None  # a view of the library's data, not a copy
    assert len(curve["spatial_frequency"]) == len(curve["v2"]) == len(curve["v2_stderr"]) > 0
    with pytest.raises(ValueError):
        curve["v2"][0] = 1.0
    simulation = pupilxt.simulate(sampling=TINY)
    assert not simulation.v2.flags.writeable and simulation.v2.base is not None
    dataset = evaluation.to_xarray() if _has("xarray") else None
    if dataset is not None:
        assert list(dataset["delta_v2"].values) == list(evaluation.delta_v2)
    if _has("pandas"):
        assert list(evaluation.to_pandas()["v2_own"]) == list(evaluation.v2_own)


def _has(module):
    try:
        __import__(module)
        return True
    except ImportError:
        return False


def test_result_reprs_and_html():
    evaluation = pupilxt.evaluate("0,2,6", sampling=TINY)
    assert repr(evaluation).startswith("<pupilxt.LayoutEvaluation: pupilxt.Layout([0, 2, 6], grid=1), worst delta V^2")
    assert "<table>" in evaluation._repr_html_() and "ΔV²" in evaluation._repr_html_()
    assert repr(pupilxt.search(5)) == "<pupilxt.SearchResult: 5 beams, optimal length 11 (proven), 2 layouts>"
    assert "satisfied" in repr(pupilxt.check("0,2,6"))


def test_to_json_from_json_round_trips():
    six = pupilxt.Condition(deltas=[0.1, 0.2, 0.3, 0.4, 0.5, 0.6], pinhole=True, name="six")
    assert pupilxt.Condition.from_json(six.to_json()).deltas == six.deltas
    assert pupilxt.Condition.from_json(six.to_json()).pinhole
    sampling = pupilxt.Sampling(pupil_px=24, seed=9)
    assert pupilxt.Sampling.from_json(sampling.to_json()) == sampling
    for layout in (pupilxt.Layout([0, 2, 6]), pupilxt.Layout([0, 0.5, 2.5]), pupilxt.layout("mroi-fourier")):
        assert pupilxt.Layout.from_json(layout.to_json()) == layout


BINARY = os.environ.get("PUPILXT_BINARY", "")


@pytest.mark.skipif(not os.path.isfile(BINARY), reason="PUPILXT_BINARY not set")
def test_omp_num_threads_is_the_thread_count_of_every_verb(tmp_path):
    import json
    small = ["--pupil-px", "16", "--realisations", "8", "--bins", "2", "--quiet"]
    verbs = {"search": (["--beams", "7"], lambda d: d["stats"]["threads"]),
             "simulate": (small, lambda d: d["threads"]),
             "evaluate": (["--layout", "0,2,6"] + small, lambda d: d["simulation"]["threads"]),
             "rank": (["--candidates", str(tmp_path / "c.json"), "--no-cache", "--verify", "1"] + small,
                      lambda d: d["ranking"][0]["simulation"]["threads"]),
             "assign": (["--layout", "0,2,6", "--array", "chara", "--telescopes", "S1,S2,E1", "--target", "point",
                         "--declination", "30"] + small, lambda d: d["search"]["threads"])}
    (tmp_path / "c.json").write_text('["0,2,6", "0,2,5"]')
    for threads in ("1", "2"):
        env = dict(os.environ, OMP_NUM_THREADS=threads)
        for verb, (arguments, used) in verbs.items():
            out = tmp_path / f"{verb}.json"
            run = subprocess.run([BINARY, verb, *arguments, "--json", str(out)], capture_output=True, text=True, env=env)
            assert run.returncode in (0, 1), run.stderr
            assert used(json.loads(out.read_text())) == int(threads), (verb, threads)
        code = ("import pupilxt; s = pupilxt.Sampling(pupil_px=16, realisations=8, bins=2)\n"
                "print(pupilxt.evaluate('0,2,6', sampling=s).to_json()['simulation']['threads'], "
                "pupilxt.simulate(sampling=s).to_json()['threads'], pupilxt.search(7).threads)")
        run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
        assert run.returncode == 0, run.stderr
        assert run.stdout.split() == [threads] * 3


VOLATILE = {"seconds", "timing_s", "wall_seconds", "threads"}


def _stable(document):
    if isinstance(document, dict):
        return {k: _stable(v) for k, v in document.items() if k not in VOLATILE}
    if isinstance(document, list):
        return [_stable(v) for v in document]
    return document


def test_results_pickle_and_deepcopy():
    evaluation = pupilxt.evaluate("0,3,9,11,16", pupilxt.Condition(pinhole=True), TINY)
    simulation = pupilxt.simulate(sampling=TINY)
    for result in (evaluation, simulation):
        for copied in (pickle.loads(pickle.dumps(result)), copy.deepcopy(result)):
            assert type(copied) is type(result)
            assert copied.to_json() == result.to_json()  # timings included: the fields themselves
            assert copied.brief_report() == result.brief_report()
    copied = pickle.loads(pickle.dumps(evaluation))
    # CHARA's light paths: calibrate() simulates the telescopes' deltas (its seconds differ run to run).
    assert _stable(pupilxt.calibrate(copied, "chara", "ud:1", telescopes="S1,S2,E1,E2,W1")) == \
        _stable(pupilxt.calibrate(evaluation, "chara", "ud:1", telescopes="S1,S2,E1,E2,W1"))


def _evaluate(seed):
    return pupilxt.evaluate("0,2,6", sampling=pupilxt.Sampling(pupil_px=16, realisations=8, bins=2, seed=seed))


def test_process_pool_evaluates_equal_serial_ones():
    import concurrent.futures
    import multiprocessing
    seeds = [1, 2, 3, 4]
    serial = [_stable(_evaluate(seed).to_json()) for seed in seeds]
    with concurrent.futures.ProcessPoolExecutor(2, mp_context=multiprocessing.get_context("spawn")) as pool:
        parallel = [_stable(result.to_json()) for result in pool.map(_evaluate, seeds)]
    assert parallel == serial


def test_per_baseline_columns_are_read_only_views():
    evaluation = pupilxt.evaluate("0,2,6", sampling=TINY)
    for name in ("spatial_frequency", "v2_own", "v2_measured", "delta_v2", "delta_v2_stderr", "dc"):
        column = getattr(evaluation, name)
        assert not column.flags.writeable and column.base is not None, name
        assert list(column) == [getattr(b, name) for b in evaluation.baselines], name


def test_search_and_check_results_pickle():
    for result in (pupilxt.search(6, min_spacing=2), pupilxt.check("0,2,6"), pupilxt.check("0,1,2")):
        for copied in (pickle.loads(pickle.dumps(result)), copy.deepcopy(result)):
            assert type(copied) is type(result)
            assert copied.to_json() == result.to_json() and copied.brief_report() == result.brief_report()


# Rank and assign results (#20 item 3): pickling, deepcopy and value equality, at tiny sizes.
def _tiny_rank(**keywords):
    return pupilxt.rank(candidates=["0,2,6", "0,3,7", "0,2,7", "0,2,5"], sampling=TINY, verify=1, cache=False,
                        **keywords)


ASSIGN_TARGET = {"model": "ud:1", "declination_deg": 30, "hour_angle_min_h": -1, "hour_angle_max_h": 1,
                 "hour_angles": 3}


def _tiny_assign(target=None):
    return pupilxt.assign("0,2,6", "chara", ASSIGN_TARGET if target is None else target,
                          telescopes="S1,E1,W1", sampling=TINY)


def test_telescope_paths_reach_assign_and_calibrate():
    # paths= is the telescope-path table (read by it in the binding): the interpolated option
    # simulates 2 of the 3 hour angles, in assign and in calibrate() alike, and survives a pickle.
    cheap = pupilxt.assign("0,2,6", "chara", ASSIGN_TARGET, telescopes="S1,E1,W1", sampling=TINY,
                           paths={"delta_snapshots": 2, "common_path_m": 200})
    document = cheap.to_json()
    assert document["query"]["telescope_paths"]["delta_snapshots"] == 2
    assert document["query"]["telescope_paths"]["common_path_m"] == 200
    assert document["telescope_paths"]["engine_runs"] == 2
    assert [s["simulated"] for s in document["telescope_paths"]["snapshots"]] == [True, False, True]
    assert _stable(pickle.loads(pickle.dumps(cheap)).to_json()) == _stable(document)
    again = pupilxt.calibrate(cheap.evaluations[0], "chara", ASSIGN_TARGET, telescopes=cheap.best_telescopes,
                              paths={"delta_snapshots": 2, "common_path_m": 200})
    assert again["worst_error"] == document["best"]["worst_error"]
    assert again["telescope_paths"]["interpolated_snapshots"] == 1
    for bad, message in (({"delta_snapshots": 1}, "paths.delta_snapshots"), ({"delta_model": "sideways"}, "delta_model"),
                         ({"throw_m": 3}, "paths.throw_m")):
        with pytest.raises(ValueError, match=message):
            pupilxt.calibrate(cheap.evaluations[0], "chara", ASSIGN_TARGET, telescopes="S1,E1,W1", paths=bad)
    with pytest.raises(TypeError, match="paths"):
        pupilxt.assign("0,2,6", "chara", ASSIGN_TARGET, telescopes="S1,E1,W1", sampling=TINY, paths="per_position")
    # rank(array=..., target=...) ranks by the best assignment, with the same paths (rank --array).
    ranked = pupilxt.rank(candidates=["0,2,6", "0,2,5"], array="chara", target=ASSIGN_TARGET, telescopes="S1,E1,W1",
                          sampling=TINY, cache=False, verify=1, paths={"delta_snapshots": 2}).to_json()
    assert ranked["query"]["observation"]["telescope_paths"]["delta_snapshots"] == 2
    assert ranked["query"]["observation"]["metric"] == "absolute_error"
    assert "best_assignment_score" in ranked["all_candidates"][0]
    with pytest.raises(ValueError, match="target"):
        pupilxt.rank(candidates=["0,2,6"], array="chara", sampling=TINY, cache=False)


def test_rank_and_assign_results_pickle_and_deepcopy(tmp_path):
    for result in (_tiny_rank(), _tiny_assign()):
        for copied in (pickle.loads(pickle.dumps(result)), copy.deepcopy(result)):
            assert type(copied) is type(result)
            assert copied.to_json() == result.to_json()  # timings included: the fields themselves
            assert copied.brief_report() == result.brief_report()
            assert copied == result
    # CHARA gives light paths: assign's beams have their telescopes' deltas (#22), which the pickle keeps.
    chara = pickle.loads(pickle.dumps(_tiny_assign())).to_json()
    assert chara["telescope_paths"]["model"] == "per_telescope"
    # On an array without light paths calibrate() and assign are per position alike.
    chara = chara["array"]
    chara.pop("light_path_beam_diameter_m")
    plain = tmp_path / "chara-without-light-paths.json"
    plain.write_text(json.dumps(chara))
    assigned = pickle.loads(pickle.dumps(pupilxt.assign("0,2,6", str(plain), ASSIGN_TARGET, telescopes="S1,E1,W1",
                                                        sampling=TINY)))
    assert assigned.to_json()["telescope_paths"] is None
    again = pupilxt.calibrate(assigned.evaluations[0], str(plain), ASSIGN_TARGET, telescopes=assigned.best_telescopes)
    assert again["snapshots"] == assigned.to_json()["best"]["snapshots"]


# States pickled by older modules (tests/python/pickles/write_results.py wrote them): the one of
# main 43b6ebf (before the pickle states were written from one table of entries each) and an older
# one that predates the pixel detector and the separation range (its SimulationResult grids have 9
# fields, its ConditionEvaluation 11). Each still loads, and the state the loaded result gives
# holds every field that module wrote, as it wrote it: 43b6ebf's exactly, the older one's with the
# newer fields after them.
PICKLES = os.path.join(os.path.dirname(__file__), "pickles")


def _same_fields(new, old, exact, where="state"):
    # sequences field by field, reals by their repr (NaN equals NaN), the rest by ==
    if isinstance(old, (tuple, list)):
        assert type(new) is type(old) and (len(new) == len(old) if exact else len(new) >= len(old)), where
        for k, value in enumerate(old):
            _same_fields(new[k], value, exact, f"{where}[{k}]")
    elif isinstance(old, float):
        assert repr(new) == repr(old), where
    else:
        assert new == old, where


@pytest.mark.parametrize("written_by", ["43b6ebf", "older"])
@pytest.mark.parametrize("name", ["evaluate", "simulate", "search", "check", "rank", "assign"])
def test_a_pickle_of_the_older_code_loads(name, written_by):
    import lzma
    with lzma.open(os.path.join(PICKLES, f"results-{written_by}.pickle.xz"), "rb") as f:
        result, state = pickle.load(f)[name]
    result = pickle.loads(result)
    _same_fields(result.__getstate__(), pickle.loads(state), exact=written_by == "43b6ebf")
    again = pickle.loads(pickle.dumps(result))
    assert again == result and again.to_json() == result.to_json()


@pytest.mark.parametrize("make", [_tiny_rank, _tiny_assign, lambda: pupilxt.evaluate("0,2,6", sampling=TINY),
                                  lambda: pupilxt.simulate(sampling=TINY), lambda: pupilxt.search(5),
                                  lambda: pupilxt.check("0,2,6")], ids=["rank", "assign", "evaluate", "simulate",
                                                                       "search", "check"])
def test_a_stale_pickle_is_a_value_error(make):
    result = make()
    state = result.__getstate__()
    stale = type(result).__new__(type(result))
    with pytest.raises(ValueError, match="pickle: damaged"):
        stale.__setstate__(state[:-1])


def test_results_equal_by_value_and_unhashable():
    a, b = pupilxt.evaluate("0,2,6", sampling=TINY), pupilxt.evaluate("0,2,6", sampling=TINY)
    assert a == b and not (a != b)
    assert a != pupilxt.evaluate("0,2,6", sampling=pupilxt.Sampling(pupil_px=16, realisations=8, bins=2, seed=2))
    assert a != pupilxt.evaluate("0,2,7", sampling=TINY) and a != "0,2,6" and a != a.to_json()
    assert pupilxt.simulate(sampling=TINY) == pupilxt.simulate(sampling=TINY)
    assert pupilxt.search(5) == pupilxt.search(5) != pupilxt.search(6)
    assert pupilxt.check("0,2,6") == pupilxt.check("0,2,6") != pupilxt.check("0,1,2")
    assert _tiny_rank() == _tiny_rank() != _tiny_rank(top=2)
    one_thread = pupilxt.evaluate("0,2,6", sampling=pupilxt.Sampling(pupil_px=16, realisations=8, bins=2, threads=1))
    assert one_thread == a  # the thread count is the run's, not the result's
    for result in (a, _tiny_rank(), _tiny_assign(), pupilxt.search(5)):
        with pytest.raises(TypeError, match="unhashable"):
            hash(result)


# A target's hour angles: a count (from hour_angle_min_h to hour_angle_max_h), the text of
# --hour-angles, or a list/array of evenly spaced hours (#20 item 3).
def test_target_hour_angles_as_a_list_text_or_count():
    evaluation = pupilxt.evaluate("0,2,6", sampling=TINY)

    def calibrated(**hour_angles):
        return pupilxt.calibrate(evaluation, "chara", {"model": "ud:1", "declination_deg": 30, **hour_angles},
                                 telescopes="S1,E1,W1", paths={"delta_model": "per_position"})

    counted = calibrated(hour_angle_min_h=-1.5, hour_angle_max_h=1.5, hour_angles=4)
    assert [s["hour_angle_h"] for s in counted["snapshots"]] == [-1.5, -0.5, 0.5, 1.5]
    forms = [[-1.5, -0.5, 0.5, 1.5], np.linspace(-1.5, 1.5, 4), (-1.5, -0.5, 0.5, 1.5), "-1.5:1.5:4"]
    if u is not None:
        forms.append(np.linspace(-1.5, 1.5, 4) * u.hourangle)
        forms.append(np.linspace(-90, 90, 4) * u.min)
    for form in forms:
        assert calibrated(hour_angles=form) == counted, repr(form)
    assert [s["hour_angle_h"] for s in calibrated(hour_angles=[0.5])["snapshots"]] == [0.5]
    assert [s["hour_angle_h"] for s in calibrated(hour_angles="0.5")["snapshots"]] == [0.5]
    assert len(calibrated(hour_angles="-1:1")["snapshots"]) == 5  # MIN:MAX: 5 samples, as the CLI
    # The same forms in assign, whose document states the range it read.
    query = _tiny_assign({"model": "ud:1", "declination_deg": 30, "hour_angles": np.array([-1.0, 0, 1])}).to_json()
    assert (query["query"]["target"]["hour_angles"], query["hour_angles_h"]) == (3, [-1.0, 0.0, 1.0])
    bad = [([-1, 0, 2], "not evenly spaced"), ([1, 0, -1], "not ascending"), ([], "has 0 hour angles"),
           ("1:2:3:4", "cannot read"), ("-1:1:0", "N must be"), (np.arange(1001) / 100, "has 1001"),
           ([0, float("nan")], "target.hour_angles"), ({"a": 1}, "target.hour_angles")]
    for value, message in bad:
        with pytest.raises(ValueError, match="target.hour_angles"):
            calibrated(hour_angles=value)
        with pytest.raises(ValueError, match=message):
            calibrated(hour_angles=value)
    with pytest.raises(ValueError, match="target.hour_angles: .*excludes hour_angle_min_h"):
        calibrated(hour_angles=[-1, 0, 1], hour_angle_min_h=-1)
    with pytest.raises(ValueError, match="target.hour_angle_min_h"):
        calibrated(hour_angles=[13, 14])


def test_calibrate_as_frame_is_the_document_as_rows():
    pandas = pytest.importorskip("pandas")
    evaluation = pupilxt.evaluate("0,2,6", sampling=TINY)
    target = {"model": "ud:1", "declination_deg": 30, "hour_angles": "-1:1:3", "wavelengths_um": [1.6, 2.2]}
    document = pupilxt.calibrate(evaluation, "chara", target, telescopes="S1,E1,W1")
    frame = pupilxt.calibrate(evaluation, "chara", target, telescopes="S1,E1,W1", as_frame=True)
    assert isinstance(frame, pandas.DataFrame)
    assert len(frame) == 3 * 2 * 3 == sum(len(s["baselines"]) for s in document["snapshots"])
    assert sorted(set(frame["hour_angle_h"])) == [-1.0, 0.0, 1.0] and sorted(set(frame["wavelength_um"])) == [1.6, 2.2]
    row = 0
    for snapshot in document["snapshots"]:
        for baseline in snapshot["baselines"]:
            got = frame.iloc[row]
            assert (got["hour_angle_h"], got["wavelength_um"], got["condition"]) == \
                (snapshot["hour_angle_h"], snapshot["wavelength_um"], snapshot["condition"])
            assert [got["telescope_i"], got["telescope_j"]] == baseline["telescopes"]
            assert [got["position_i"], got["position_j"]] == baseline["positions"]
            for key in ("v2_true", "v2_calibrated", "error", "sky_baseline_m", "u_m", "v_m"):
                assert got[key] == baseline[key], key
            assert got["dominant_term"] == baseline["dominant"]["term"]
            row += 1
    assert frame.attrs["worst_error"] == document["worst_error"] == frame["error"].abs().max()
    assert frame["v2_calibrated"].dtype == np.float64


def test_rank_reports_its_top_verify_all_verified():
    # Screened figures can be optimistic: a verified candidate then falls below screened ones. The
    # ranking's best `verify` must still all be verified (more are verified until they are).
    # 5 beams to length 20, verify 1: the first verified candidate falls, 4 are verified in the end;
    # tests/golden's rank-small (4 beams to 12, verify 2): its 2 verified stay on top, none more.
    sampling = pupilxt.Sampling(pupil_px=32, realisations=40, bins=4, seed=7)
    for beams, max_length, verify, verified in ((5, 20, 1, 4), (4, 12, 2, 2), (4, 12, 1, 1)):
        result = pupilxt.rank(beams, max_length=max_length, sampling=sampling, verify=verify, cache=False)
        assert all(c.verified for c in result.all[:verify]), [(c.rank, c.verified) for c in result.all[:verify + 2]]
        assert all(r.verified for r in result.ranking[:verify])
        assert sum(c.verified for c in result.all) == verified
        assert [c.rank for c in result.all] == list(range(1, len(result.all) + 1))

def test_triangles_are_numpy_arrays_of_the_json_figures():
    evaluation = pupilxt.evaluate("0,2,6,9", sampling=TINY)
    triangles = evaluation.triangles
    assert triangles["beams"].shape == (4, 3)
    assert [list(b) for b in triangles["beams"]] == [[0, 1, 2], [0, 1, 3], [0, 2, 3], [1, 2, 3]]
    assert list(triangles["independent"]) == [True, True, True, False]
    document = evaluation.to_json()["triangles"]
    for name in ("closure_phase_deg", "closure_phase_stderr_deg", "closure_phase_bias_deg", "t3_amplitude",
                 "t3_amplitude_bias"):
        assert isinstance(triangles[name], np.ndarray), name
        assert list(triangles[name]) == [t[name] for t in document], name
    assert list(triangles["condition"]) == [t["condition"] for t in document]
    assert pupilxt.evaluate("0,2", sampling=TINY).triangles["beams"].shape == (0, 3)


def test_calibrated_closure_phases_are_numpy_arrays_of_the_json():
    target = dict(ASSIGN_TARGET, model="binary:3:40:0.4")
    result = pupilxt.assign("0,2,6", "chara", target, telescopes="S1,E1,W1", sampling=TINY, metric="closure-phase")
    for which in ("best", "worst"):
        arrays, document = result.closure_phases(which), result.to_json()[which]
        assert [list(p) for p in arrays["positions"]] == [[0, 1, 2]]
        assert arrays["closure_phase_error_deg"].shape == (len(document["snapshots"]), 1)
        for name in ("closure_phase_calibrated_deg", "closure_phase_true_deg", "closure_phase_error_deg",
                     "longest_baseline_m"):
            assert isinstance(arrays[name], np.ndarray), name
            assert list(arrays[name][:, 0]) == [s["triangles"][0][name] for s in document["snapshots"]], name
        assert arrays["worst_closure_phase_error_deg"] == np.abs(arrays["closure_phase_error_deg"]).max()
    assert result.to_json()["ranking"][0]["score"] == result.closure_phases()["worst_closure_phase_error_deg"]
    with pytest.raises(ValueError, match="which"):
        result.closure_phases("middle")
    # calibrate() on assign's own (pickled) point-source evaluation gives the same closure phases.
    evaluation = pickle.loads(pickle.dumps(result.evaluations[0]))
    again = pupilxt.calibrate(evaluation, "chara", target, telescopes=result.best_telescopes)
    assert np.array_equal(again["closure_phases"]["closure_phase_error_deg"],
                          result.closure_phases()["closure_phase_error_deg"])
    # An evaluation without closure terms has none.
    plain = pupilxt.evaluate("0,2,6", sampling=TINY)
    assert "closure_phases" not in pupilxt.calibrate(plain, "chara", target, telescopes="S1,E1,W1")
    split = pupilxt.evaluate("0,2,6", sampling=TINY, closure_terms=True)
    assert "closure_phases" in pupilxt.calibrate(split, "chara", target, telescopes="S1,E1,W1")


def test_triangles_leak_breakdown_is_numpy_arrays_of_the_json_pairs():
    evaluation = pupilxt.evaluate("0,2,6,9", sampling=TINY)
    leak = evaluation.triangles["leak"]
    pairs = 6 * 4 - 9
    assert leak["own"].shape == (4, pairs)
    assert leak["terms"].shape == (4, pairs, 3, 2)
    document = evaluation.to_json()["triangles"]
    for t, entry in enumerate(document):
        # The JSON lists the pairs largest first; the arrays keep one order: the same set of shares.
        assert sorted(leak["closure_phase_deg"][t]) == sorted(p["closure_phase_deg"] for p in entry["leak"]["pairs"])
        assert evaluation.triangles["closure_phase_bias_pairs_deg"][t] == entry["leak"]["closure_phase_bias_pairs_deg"]


def test_rank_by_closure_phase_from_python():
    result = pupilxt.rank(candidates=["0,2,6", "0,3,7", "0,2,7", "0,2,5"], sampling=TINY, verify=1, cache=False,
                          metric="closure_phase")
    assert result.to_json()["query"]["metric"] == "closure_phase"
    assert result.all[0].verified
    assert all(c.worst_closure_phase_bias_deg >= 0 for c in result.all)
    assert len(result.all[0].worst_triangle) == 3
    both = pupilxt.rank(candidates=["0,2,6", "0,3,7", "0,2,7", "0,2,5"], sampling=TINY, verify=1, cache=False,
                        metric="both")
    assert both.all[0].pareto_layer == 1
    with pytest.raises(ValueError, match="metric"):
        pupilxt.rank(candidates=["0,2,6", "0,3,7"], sampling=TINY, cache=False, metric="sideways")


# One keyword reader for every table-driven parameter set (#19): per table a real field and a flag.
KEYWORD_TABLES = [
    (pupilxt.Condition, "beta", 1 if u is None else u.one, "pinhole"),
    (pupilxt.Sampling, "time_limit_hours", 1 if u is None else u.hour, "force"),
    (pupilxt.Detector, "frame_time_ms", 1 if u is None else u.ms, "simulate_pixels"),
]


@pytest.mark.parametrize("make, real, unit, flag", KEYWORD_TABLES)
def test_keyword_numbers_one_reader(make, real, unit, flag):
    assert getattr(make(**{real: 2.5}), real) == 2.5
    assert getattr(make(**{real: np.array(2.5)}), real) == 2.5       # a 0-d array
    assert getattr(make(**{real: np.float32(2.5)}), real) == 2.5     # a numpy scalar
    assert getattr(make(**{real: np.int16(3)}), real) == 3.0
    for bad, word in [(np.array([2.5, 3.0]), "ndarray"), (None, "NoneType"), (True, "bool"), ([2.5], "list")]:
        with pytest.raises(TypeError, match=f"^{real}: expected a number, got {word}$"):
            make(**{real: bad})


@needs_astropy
@pytest.mark.parametrize("make, real, unit, flag", KEYWORD_TABLES)
def test_keyword_quantities_in_the_fields_unit(make, real, unit, flag):
    assert getattr(make(**{real: 2.5 * unit}), real) == pytest.approx(2.5, rel=1e-15)
    other = {"beta": 2.5 * u.one, "time_limit_hours": 150 * u.min, "frame_time_ms": 0.0025 * u.s}[real]
    assert getattr(make(**{real: other}), real) == pytest.approx(2.5, rel=1e-12)
    with pytest.raises(u.UnitConversionError, match=real):
        make(**{real: 2.5 * u.kg})


@pytest.mark.parametrize("make, real, unit, flag", KEYWORD_TABLES)
def test_keyword_flags_one_reader(make, real, unit, flag):
    assert getattr(make(**{flag: True}), flag) is True
    assert getattr(make(**{flag: np.bool_(True)}), flag) is True
    assert getattr(make(**{flag: np.array(False)}), flag) is False
    for bad, word in [(np.array([True]), "ndarray"), (1, "int"), ("yes", "str"), (None, "NoneType")]:
        with pytest.raises(TypeError, match=f"^{flag}: expected true or false, got {word}$"):
            make(**{flag: bad})


def test_keyword_integers_refuse_text_and_reals_read_inf():
    assert pupilxt.Sampling(pupil_px=np.array(16)).pupil_px == 16
    with pytest.raises(TypeError, match="^pupil_px: expected a number, got str$"):
        pupilxt.Sampling(pupil_px="16")
    assert math.isinf(pupilxt.Condition(beta="inf").beta)  # a real's text: the library reads it
    with pytest.raises(ValueError, match="beta"):
        pupilxt.Condition(beta="many")
