"""The detector in Python (docs/detector.md): Detector(**fields) from the field table, the total
error of an evaluation as numpy arrays equal to the CLI's JSON, rank by the total error with the
winners at several magnitudes, and pickling of a rank with a detector."""
import copy
import json
import os
import pickle
import subprocess

import numpy as np
import pytest

import pupilxt

TINY = pupilxt.Sampling(pupil_px=16, realisations=8, bins=4, seed=3)


def test_detector_keywords_are_the_table_fields():
    d = pupilxt.Detector(magnitude=7, band="J", read_noise_e=2, frame_time_ms=5)
    assert (d.magnitude, d.band, d.read_noise_e, d.frame_time_ms) == (7, "J", 2, 5)
    assert pupilxt.Detector(**d.to_json()) == d
    assert pickle.loads(pickle.dumps(d)) == d and copy.deepcopy(d) == d
    assert "magnitude=7" in repr(d)
    assert d.photons_per_frame_per_telescope() < pupilxt.Detector(magnitude=6, band="J", frame_time_ms=5).photons_per_frame_per_telescope()
    for bad, name in (({"magnitude": 40}, "magnitude"), ({"throughput": 0}, "throughput"), ({"band": "Q"}, "band"),
                      ({"no_such_key": 1}, "no_such_key")):
        with pytest.raises(ValueError, match=name):
            pupilxt.Detector(**bad)


def test_total_error_arrays_equal_the_cli_json(tmp_path):
    evaluation = pupilxt.evaluate("0,2,6", conditions=pupilxt.Condition(mode="classical", beta=2), sampling=TINY, curves=False)
    error = pupilxt.total_error(evaluation, magnitude=7, read_noise_e=1)
    assert isinstance(error.sigma_v2, np.ndarray) and error.sigma_v2.shape == (3,)
    assert np.all(error.total_error >= error.sigma_v2)
    assert np.allclose(error.total_error, np.hypot(error.bias, error.sigma_v2), rtol=1e-12)
    assert error.pixels == 36
    out = tmp_path / "e.json"
    subprocess.run([os.environ.get("PUPILXT_BINARY", "pupilxt"), "evaluate", "--layout", "0,2,6", "--classical",
                    "--no-curves", "--pupil-px", "16", "--realisations", "8", "--bins", "4", "--seed", "3",
                    "--magnitude", "7", "--read-noise", "1", "--quiet", "--json", str(out)], check=True)
    rows = json.loads(out.read_text())["detector"]["baselines"]
    assert [r["sigma_v2"] for r in rows] == list(error.sigma_v2)
    assert [r["total_error"] for r in rows] == list(error.total_error)
    assert error.to_json()["baselines"][0]["sigma_v2"] == rows[0]["sigma_v2"]
    with pytest.raises(TypeError):
        pupilxt.total_error(evaluation, pupilxt.Detector(), magnitude=3)


def test_rank_by_total_error_with_winners_pickles():
    result = pupilxt.rank(candidates=["0,2,6", "0,2,5", "0,3,7"], sampling=TINY, cache=False, verify=1,
                          detector={"magnitude": 8, "read_noise_e": 3}, magnitudes=[2, 12])
    totals = [c.worst_total_error for c in result.all]
    assert totals == sorted(totals)
    assert list(result.magnitudes) == [2, 12]
    assert len(result.winners) == 2 and all(w.verified for w in result.winners)
    assert result.all[0].total_error_at_magnitudes.shape == (2,)
    assert result.ranking[0].error is not None
    assert result.ranking[0].error.worst_total_error == pytest.approx(totals[0], rel=1e-12)
    assert result.pareto_noise
    for copied in (pickle.loads(pickle.dumps(result)), copy.deepcopy(result)):
        assert copied.to_json() == result.to_json()
        assert copied == result
    plain = pupilxt.rank(candidates=["0,2,6", "0,2,5"], sampling=TINY, cache=False, verify=1)
    assert np.isnan(plain.all[0].worst_total_error) and plain.pareto_noise == [] and plain.ranking[0].error is None


def test_a_rank_pickled_before_the_detector_still_loads():
    result = pupilxt.rank(candidates=["0,2,6", "0,2,5"], sampling=TINY, cache=False, verify=1)
    state = list(result.__getstate__())
    assert len(state) == 11
    state[0] = tuple(state[0])[:9]                      # RankOptions without the detector
    state[6] = [tuple(c)[:7] for c in state[6]]         # CandidateSummary without its noise
    old = type(result).__new__(type(result))
    old.__setstate__(tuple(state[:9]))                   # RankResult without pareto_noise, winners
    assert old.to_json() == result.to_json()
