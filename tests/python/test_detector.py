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


# Every detector flag away from its default, and the keywords that say the same (the table's keys).
FLAGS = ["--magnitude", "6.5", "--band", "J", "--resolution", "30", "--throughput", "0.05", "--read-noise", "1.5",
         "--excess-noise", "1.2", "--frame-time", "5", "--observation-time", "60", "--telescope-diameter", "1.8",
         "--pixels-per-fringe", "3", "--window", "2.5", "--pixel-detector"]
FIELDS = {"magnitude": 6.5, "band": "J", "resolution": 30, "throughput": 0.05, "read_noise_e": 1.5, "excess_noise": 1.2,
          "frame_time_ms": 5, "observation_time_s": 60, "telescope_diameter_m": 1.8, "pixels_per_fringe": 3,
          "window_lambda_over_d": 2.5, "simulate_pixels": True}
SMALL = pupilxt.Sampling(pupil_px=16, realisations=24, bins=4, seed=5)   # MROI worst case: random, so pixels run
SMALL_FLAGS = ["--pupil-px", "16", "--realisations", "24", "--bins", "4", "--seed", "5", "--no-curves", "--quiet"]


def cli_document(tmp_path, *arguments):
    out = tmp_path / "cli.json"
    subprocess.run([os.environ.get("PUPILXT_BINARY", "pupilxt"), *arguments, "--json", str(out)], check=True)
    return json.loads(out.read_text())


def test_the_pixel_detector_equals_the_cli_json(tmp_path):
    detector = pupilxt.Detector(**FIELDS)
    evaluation = pupilxt.evaluate("0,2,6", sampling=SMALL, curves=False, pixel_detector=detector)
    error = pupilxt.total_error(evaluation, detector)
    document = cli_document(tmp_path, "evaluate", "--layout", "0,2,6", *SMALL_FLAGS, *FLAGS)
    assert error.to_json() == document["detector"]                      # every figure bit for bit
    rows = error.to_json()["baselines"]
    assert all(r["monte_carlo"]["frames"] == 24 for r in rows) and rows[0]["monte_carlo"]["sigma_v2"] > 0
    assert len(error.to_json()["monte_carlo_triangles"]) == 1
    assert pupilxt.Detector(**error.to_json()["detector"]) == detector
    for copied in (pickle.loads(pickle.dumps(evaluation)), copy.deepcopy(evaluation)):   # the figures travel along
        assert pupilxt.total_error(copied, detector).to_json() == error.to_json()
    plain = pupilxt.total_error(pupilxt.evaluate("0,2,6", sampling=SMALL, curves=False), detector).to_json()
    assert "monte_carlo" not in plain["baselines"][0] and "monte_carlo_triangles" not in plain
    assert [r["sigma_v2"] for r in plain["baselines"]] == [r["sigma_v2"] for r in rows]   # the closed form alike


def test_a_bad_pixel_detector_names_the_keyword():
    for bad, name in (({"read_noise_e": -1}, "pixel_detector.read_noise_e"), ({"band": "Q"}, "pixel_detector.band"),
                      ({"no_such_key": 1}, "pixel_detector.no_such_key")):
        with pytest.raises(ValueError, match=name):
            pupilxt.evaluate("0,2,6", sampling=TINY, pixel_detector=bad)
    mutated = pupilxt.Detector()
    mutated.window_lambda_over_d = 0.1                                 # an attribute set past the constructor's check
    with pytest.raises(ValueError, match=r"pixel_detector\.window_lambda_over_d.*\[0\.5, 100\]"):
        pupilxt.evaluate("0,2,6", sampling=TINY, pixel_detector=mutated)
    with pytest.raises(TypeError, match="pixel_detector"):
        pupilxt.evaluate("0,2,6", sampling=TINY, pixel_detector=3)


def test_the_band_equals_the_cli_json(tmp_path):
    fields = dict(FIELDS, band="H", resolution=15)                     # two channels
    band = pupilxt.band_error("0,2,6", sampling=SMALL, detector=fields, pixel_detector=pupilxt.Detector(**fields))
    flags = [f for f in FLAGS if f not in ("J", "30")]
    flags[flags.index("--band") + 1:flags.index("--band") + 1] = ["H"]
    flags[flags.index("--resolution") + 1:flags.index("--resolution") + 1] = ["15"]
    document = cli_document(tmp_path, "evaluate", "--layout", "0,2,6", *SMALL_FLAGS, *flags, "--channels")
    assert band.to_json() == document["detector"]["band"]              # every channel's figures bit for bit
    assert [c.wavelength_um for c in band.channels] == pytest.approx([1.59925, 1.72475], abs=1e-12)
    assert all("monte_carlo" in r for c in band.to_json()["channels"] for r in c["baselines"])
    assert band.worst_channel.shape == (3,) and 0 <= band.worst_baseline < 3
    assert band.channels[band.worst_channel[0]].error.total_error[0] == band.to_json()["worst_over_band"][0]["total_error"]
    with pytest.raises(ValueError, match="detector.read_noise_e"):
        pupilxt.band_error("0,2,6", sampling=TINY, detector={"read_noise_e": -1})


def test_the_band_on_an_object_equals_the_cli_json(tmp_path):
    detector = {"magnitude": 6, "resolution": 15}                     # two channels of H
    band = pupilxt.band_error("0,2,6", sampling=SMALL, detector=detector)
    section = pupilxt.object_band_error(band, "chara", "ud:0.6", telescopes="S1,E1,W1")
    document = cli_document(tmp_path, "evaluate", "--layout", "0,2,6", *SMALL_FLAGS, "--magnitude", "6",
                            "--resolution", "15", "--channels", "--array", "chara", "--telescopes", "S1,E1,W1",
                            "--target", "ud:0.6")
    assert section == document["detector"]["band"]["object"]
    assert [c["wavelength_um"] for c in section["channels"]] == [c.wavelength_um for c in band.channels]
    assert all(r["v2_object"] < 1 for r in section["worst_over_band"])
    with pytest.raises(ValueError, match="telescopes"):
        pupilxt.object_band_error(band, "chara", "ud:0.6", telescopes="S1,E1,XX")
    with pytest.raises(TypeError, match="band"):
        pupilxt.object_band_error(band.channels[0], "chara", "ud:0.6")
    for keyword in ("array", "target", "telescopes"):              # a number where a name goes names the keyword
        arguments = {"array": "chara", "target": "ud:0.6", "telescopes": "S1,E1,W1", keyword: np.float64(3)}
        with pytest.raises(TypeError, match=f"^{keyword}: "):
            pupilxt.object_band_error(band, **arguments)


def test_rank_with_the_detector_equals_the_cli_json(tmp_path):
    names = ["0,2,6", "0,2,5", "0,3,7"]
    (tmp_path / "c.json").write_text(json.dumps(names))
    detector = {k: v for k, v in FIELDS.items() if k != "simulate_pixels"}
    result = pupilxt.rank(candidates=names, sampling=TINY, cache=False, verify=1, detector=detector, magnitudes=[3, 6, 9])
    flags = [f for f in FLAGS if f != "--pixel-detector"]
    document = cli_document(tmp_path, "rank", "--candidates", str(tmp_path / "c.json"), "--pupil-px", "16",
                            "--realisations", "8", "--bins", "4", "--seed", "3", "--no-cache", "--verify", "1",
                            "--quiet", *flags, "--magnitudes", "3:9:3")
    assert pupilxt._without_run_keys(result.to_json()) == pupilxt._without_run_keys(document)
