# Writes tests/python/pickles/results-older.pickle.xz (and results-43b6ebf.pickle.xz) with an older module (test_python_values.py
# says which):
#   PYTHONPATH=<that build>/python /usr/bin/python3 write_results.py results-older.pickle.xz
# The states that module's pickling code gives a few small results: each result's pickle
# and its state (__getstate__) pickled on its own.
import lzma, pickle, sys
import pupilxt
TINY = pupilxt.Sampling(pupil_px=8, realisations=4, bins=2)
target = {"model": "ud:1", "declination_deg": 30, "hour_angle_min_h": -1, "hour_angle_max_h": 1, "hour_angles": 3}
results = {
    "evaluate": pupilxt.evaluate("0,3,7,9", pupilxt.Condition(pinhole=True), TINY),
    "simulate": pupilxt.simulate(sampling=TINY),
    "search": pupilxt.search(5),
    "check": pupilxt.check("0,1,2"),
    "rank": pupilxt.rank(candidates=["0,2,6", "0,3,7"], sampling=TINY, verify=1, cache=False),
    "assign": pupilxt.assign("0,2,6", "chara", target, telescopes="S1,E1,W1", sampling=TINY),
}
out = {k: (pickle.dumps(v, protocol=4), pickle.dumps(v.__getstate__(), protocol=4)) for k, v in results.items()}
with lzma.open(sys.argv[1], "wb") as f:
    pickle.dump(out, f, protocol=4)
