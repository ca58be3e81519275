"""Property-based sweep of every public pupilxt function's arguments (Debian python3-hypothesis).

Each public function is called with keyword arguments drawn from ints (huge ones too), floats (NaN,
infinities, subnormals), numpy scalars and arrays of every int/float dtype (0-d included), astropy
Quantities (when astropy is importable), strings, None, lists and dicts. A call may raise any of the
documented exceptions (ValueError, TypeError, OSError, MemoryError, astropy's UnitConversionError
is a ValueError); it must not crash the interpreter (this script runs in a subprocess of
test_argument_sweep.py, so a segfault fails that test), and it must not raise SystemError or
RuntimeError, which are the converter's or pybind11's internal failures, not the caller's.

The long verbs get a tiny Sampling (their own Sampling is swept through Sampling(...)) and a 2-s
alarm: the library polls signals, so a run that is valid but long stops with the alarm's exception.

    python3 sweep_arguments.py EXAMPLES_PER_FUNCTION [TARGET ...]   (one line per function, exit 1 on a failure)
"""
import inspect
import os
import resource
import signal
import sys
import tempfile
import time

import numpy as np
from hypothesis import HealthCheck, given, settings, strategies as st

import pupilxt

try:
    import astropy.units as u
except ImportError:  # astropy is optional for pupilxt: the sweep then has no Quantities
    u = None

INTEGER_DTYPES = [np.int8, np.int16, np.int32, np.int64, np.uint8, np.uint16, np.uint32, np.uint64]
REAL_DTYPES = [np.float16, np.float32, np.float64]


class Alarm(Exception):
    pass


def _alarm(signum, frame):
    raise Alarm()


def numpy_values():
    small_int = st.integers(min_value=-3, max_value=300)
    scalar = st.one_of(
        st.builds(lambda v, t: t(v % 127), small_int, st.sampled_from(INTEGER_DTYPES)),
        st.builds(lambda v, t: t(v), st.floats(allow_nan=True, allow_infinity=True, width=16),
                  st.sampled_from(REAL_DTYPES)),
        st.builds(np.bool_, st.booleans()))
    arrays = st.builds(lambda values, t, shape: np.array(values, dtype=t).reshape(shape) if shape else
                       np.array(values[0] if values else 0, dtype=t),
                       st.lists(st.floats(-10, 100, allow_nan=False), min_size=1, max_size=6),
                       st.sampled_from(REAL_DTYPES + INTEGER_DTYPES[:4]), st.sampled_from([None, (-1,), (1, -1)]))
    return st.one_of(scalar, arrays)


def quantities():
    if u is None:
        return st.nothing()
    units = st.sampled_from([u.one, u.m, u.um, u.mm, u.deg, u.arcsec, u.mas, u.s, u.hourangle, u.kg])
    numbers = st.one_of(st.floats(-1e3, 1e3), st.just(float("nan")), st.lists(st.floats(0, 10), min_size=1, max_size=5))
    return st.builds(lambda v, unit: np.asarray(v) * unit, numbers, units)


def plain_values():
    return st.one_of(
        st.none(), st.booleans(),
        st.integers(min_value=-(2 ** 70), max_value=2 ** 70),
        st.integers(min_value=-5, max_value=300),
        st.floats(allow_nan=True, allow_infinity=True),
        st.floats(min_value=-20, max_value=20),
        st.sampled_from([0.1 + 0.2, 1e-300, 1e308, -0.0, 5e-324, 2 ** 63, 2 ** 64, 2 ** 64 - 1]),
        st.sampled_from(["", "inf", "-inf", "nan", "0.5", "2", "abc", "0,2,6", "mroi-fourier", "chara",
                         "ud:2", "point", "binary:5:30:0.5", "atmosphere", "classical", "gaussian", "auto",
                         "absolute", "relative", "bias", "S1,S2,E1", "\x00", "é"]),
        st.text(max_size=8))


LEAVES = st.one_of(plain_values(), numpy_values(), quantities())
# One level of nesting (lists, pairs, small dicts of leaves): what the parameters take, and cheap to
# draw (st.recursive made drawing, not the calls, most of the sweep's time).
VALUES = st.one_of(LEAVES, st.lists(LEAVES, max_size=5), st.tuples(LEAVES, LEAVES),
                   st.dictionaries(st.sampled_from(["beam_diameter_m", "length_per_beam_m", "model", "x", "alpha",
                                                    "hour_angles", "declination_deg", "right_ascension_h"]),
                                   LEAVES, max_size=3))

CONDITION_KEYS = ["name", "mode", "alpha", "beta", "delta", "gamma", "deltas", "tiptilt", "remove_modes",
                  "remove_modes_first", "remove_modes_last", "pinhole", "pinhole_radius", "gaussian_diameter",
                  "outer_scale", "physical", "not_a_key"]
DETECTOR_KEYS = ["magnitude", "band", "resolution", "throughput", "read_noise_e", "frame_time_ms", "observation_time_s",
                 "telescope_diameter_m", "pixels_per_fringe", "window_lambda_over_d", "not_a_key"]
SAMPLING_KEYS = ["pupil_px", "propagation_grid", "image_grid", "realisations", "bins", "seed", "threads",
                 "memory_limit_gib", "time_limit_hours", "force", "not_a_key"]


def tiny():
    return pupilxt.Sampling(pupil_px=8, realisations=2, bins=2, threads=1)


_EVALUATION = []


def evaluation():
    # One tiny evaluation of a 3-beam layout, made once: calibrate and write_oifits read it.
    if not _EVALUATION:
        _EVALUATION.append(pupilxt.evaluate("0,2,6", sampling=tiny()))
    return _EVALUATION[0]


_BAND = []


def band():
    # One tiny one-channel band of the same layout, made once: object_band_error reads it.
    if not _BAND:
        _BAND.append(pupilxt.band_error("0,2,6", sampling=tiny(), detector={"resolution": 3}))
    return _BAND[0]


def write_evaluation_oifits(**kwargs):
    evaluation().write_oifits(**kwargs)


def set_condition_field(**kwargs):
    condition = pupilxt.Condition()
    for key, value in kwargs.items():
        setattr(condition, key, value)


# Each target: (name, callable, keyword names swept, fixed keywords). The long verbs' sampling is
# fixed tiny; their conditions are swept through Condition(...) below.
TARGETS = [
    ("Condition", pupilxt.Condition, CONDITION_KEYS, {}),
    ("Condition.setattr", set_condition_field, [k for k in CONDITION_KEYS if k not in ("physical", "remove_modes", "not_a_key")], {}),
    ("Sampling", pupilxt.Sampling, SAMPLING_KEYS, {}),
    ("Layout", pupilxt.Layout, ["positions", "grid"], {}),
    ("layout", pupilxt.layout, ["argument", "grid"], {}),
    ("search", pupilxt.search, ["beams", "grid", "min_spacing", "min_baseline", "gap", "max_length", "slack",
                                "limit", "threads"], {}),
    ("check", pupilxt.check, ["layout", "grid", "min_spacing", "min_baseline", "gap", "optimum", "threads"], {}),
    ("conditions_from_physical", pupilxt.conditions_from_physical,
     ["telescope_diameter_m", "seeing_fwhm_arcsec", "r0_at_500nm_m", "seeing_factor", "wavelength_um",
      "zenith_angle_deg", "legs", "beta", "pinhole"], {}),
    ("physical_to_dimensionless", pupilxt.physical_to_dimensionless,
     ["telescope_diameter_m", "seeing_fwhm_arcsec", "wavelength_um", "legs", "zenith_angle_deg"], {}),
    ("simulate", pupilxt.simulate, ["condition", "separation", "progress"], {"sampling": tiny}),
    ("evaluate", pupilxt.evaluate, ["layout", "conditions", "curves", "checkpoint", "pixel_detector"], {"sampling": tiny}),
    # The band's detector defaults to one channel (H at R = 3) when the sweep draws none.
    ("band_error", pupilxt.band_error, ["layout", "conditions", "detector", "physical", "pixel_detector"],
     {"sampling": tiny}),
    ("object_band_error", pupilxt.object_band_error, ["band", "array", "target", "telescopes"], {}),
    # rank searches its own candidates only when given none: a search's listing is not yet estimated
    # before the run (issue #21 item 5; a 4-beam rank to length 300 passed 1.2 GB in 20 s), so the
    # sweep always hands it candidates (swept or the default two) and leaves max_length out.
    ("rank", pupilxt.rank, ["beams", "min_spacing", "candidates", "top", "verify", "cache", "detector", "magnitudes"],
     {"sampling": tiny, "cache": lambda: False}),
    ("assign", pupilxt.assign, ["layout", "array", "target", "telescopes", "calibrator", "calibrator_alpha_factor",
                                "metric", "top", "exhaustive_beams", "restarts"], {"sampling": tiny}),
    ("Detector", pupilxt.Detector, DETECTOR_KEYS, {}),
    ("total_error", pupilxt.total_error, ["evaluation", "detector"] + DETECTOR_KEYS, {}),
    ("calibrate", pupilxt.calibrate, ["evaluation", "array", "target", "telescopes", "calibrator", "as_frame"], {}),
    ("LayoutEvaluation.write_oifits", write_evaluation_oifits,
     ["path", "array", "target", "telescopes", "date", "right_ascension_h", "resolution"], {}),
]
REQUIRED = {"calibrate": ["evaluation", "array", "target", "telescopes"], "total_error": ["evaluation"],
            "LayoutEvaluation.write_oifits": ["path", "array", "target", "telescopes"],
            "Layout": ["positions"], "layout": ["argument"], "search": ["beams"], "check": ["layout"],
            "evaluate": ["layout"], "band_error": ["layout", "detector"],
            "object_band_error": ["band", "array", "target", "telescopes"], "assign": ["layout", "array", "target", "telescopes"],
            "conditions_from_physical": ["legs"], "physical_to_dimensionless": ["legs"], "rank": ["candidates"]}
DEFAULTS = {"evaluation": evaluation, "band": band, "detector": {"resolution": 3}, "path": "sweep.fits", "beams": 3, "layout": "0,2,6", "positions": "0,2,6", "argument": "0,2,6", "array": "chara",
            "target": {"model": "point", "declination_deg": 30}, "telescopes": "S1,S2,E1", "candidates": ["0,2,6", "0,2,5"], "legs": [{"beam_diameter_m": 0.02, "length_per_beam_m": [1.0, 2.0, 3.0]}]}
ALLOWED = (ValueError, TypeError, OSError, MemoryError, KeyError, IndexError, OverflowError, ImportError, Alarm)


def sweep(name, function, keys, fixed, examples):
    tally = {"examples": 0, "raised": 0, "returned": 0, "alarms": 0, "memory": 0}
    failures = []

    @settings(max_examples=examples, deadline=None, database=None, derandomize=True,
              suppress_health_check=list(HealthCheck))
    @given(st.dictionaries(st.sampled_from(keys), VALUES, max_size=len(keys)))
    def one(kwargs):
        for key in REQUIRED.get(name, []):
            kwargs.setdefault(key, DEFAULTS[key]() if callable(DEFAULTS[key]) else DEFAULTS[key])
        for key, make in fixed.items():
            kwargs[key] = make()
        tally["examples"] += 1
        signal.setitimer(signal.ITIMER_REAL, 2.0)
        try:
            function(**kwargs)
            tally["returned"] += 1
        except Alarm:
            tally["alarms"] += 1
        except MemoryError:
            tally["memory"] += 1
        except ALLOWED:
            tally["raised"] += 1
        except Exception as error:  # SystemError, RuntimeError, ...: the binding's own failure
            failures.append(f"{name}({kwargs!r}): {type(error).__name__}: {error}")
        finally:
            signal.setitimer(signal.ITIMER_REAL, 0)

    one()
    return tally, failures


def main():
    examples = int(sys.argv[1]) if len(sys.argv) > 1 else 200
    # A safety net for the machine: a call that allocates without bound ends as a MemoryError at
    # 6 GiB of address space (counted and printed), not as the kernel's OOM killer.
    resource.setrlimit(resource.RLIMIT_AS, (6 << 30, 6 << 30))
    signal.signal(signal.SIGALRM, _alarm)
    work = tempfile.TemporaryDirectory(prefix="pupilxt-sweep-")
    os.chdir(work.name)  # swept checkpoint names land here, not in the tree
    all_failures = []
    only = set(sys.argv[2:])  # names of targets to sweep (all when none)
    for name, function, keys, fixed in TARGETS:
        if only and name not in only:
            continue
        start = time.monotonic()
        tally, failures = sweep(name, function, keys, fixed, examples)
        all_failures += failures
        print(f"sweep: {name}: {tally['examples']} examples, {tally['raised']} raised, {tally['returned']} returned, "
              f"{tally['alarms']} stopped at 2 s, {tally['memory']} MemoryError, {len(failures)} internal errors, {time.monotonic() - start:.1f} s",
              flush=True)
    for failure in all_failures[:20]:
        print("FAIL", failure[:400])
    os.chdir("/")
    work.cleanup()
    return 1 if all_failures else 0


if __name__ == "__main__":
    sys.exit(main())
