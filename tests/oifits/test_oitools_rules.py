#!/usr/bin/python3
"""Every kind of OIFITS file the tests write passes oitools' rules (oitools_rules.py): the writer's
synthetic file (the doctest case test_oifits_file.py reads), and evaluate and assign with an
observation, among them a track across 0 h UT in three channels (ctest oifits_rules).

    test_oitools_rules.py PUPILXT_BINARY PUPILXT_TESTS

Beyond the rules, the track across 0 h UT must run on into the next date (MJD-END - MJD-OBS is
the 6 h of hour angle in solar time, not 22.9 h), EFF_BAND must follow --resolution, OBSTECH
must say the data are simulated, VIS2ERR must be at least the floor the header states, and the
OI_T3 errors at least theirs (T3PERFLR, T3AERFLR). Each
rule must also catch a file broken on purpose, so a rule that cannot fail fails this test.
"""
import math
import os
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)

TINY = ["--pupil-px", "24", "--realisations", "100", "--bins", "4", "--quiet"]
# CHARA at RA 0 h on 2027-01-01: hour angle -3 h is 22.1 h UT, +3 h is 4.1 h UT the next day.
ACROSS_MIDNIGHT = ["--array", "chara", "--target", "ud:2", "--ra", "0", "--declination", "30",
                   "--hour-angles", "-3:3:7", "--wavelengths", "1.55,1.65,1.75", "--date", "2027-01-01"]
SIDEREAL_RATE = 1.00273790935


def run(command):
    done = subprocess.run(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, universal_newlines=True)
    if done.returncode != 0:
        raise SystemExit("FAIL: %s: exit %d\n%s" % (" ".join(command), done.returncode, done.stdout))
    return done.stdout


def write_files(binary, tests, folder):
    """name -> (path, expected resolution): one file of each kind the tests write."""
    files = {}
    synthetic = os.path.join(folder, "synthetic.fits")
    env = dict(os.environ, PUPILXT_OIFITS_OUT=synthetic)
    done = subprocess.run([tests, "--test-case=oifits writes a synthetic file*"], env=env, stdout=subprocess.PIPE,
                          stderr=subprocess.STDOUT, universal_newlines=True)
    if done.returncode != 0 or not os.path.isfile(synthetic):
        raise SystemExit("FAIL: the synthetic writer case\n" + done.stdout)
    files["synthetic"] = (synthetic, None)
    for name, command, resolution in [
        ("evaluate-midnight", ["evaluate", "--layout", "0,2,9,14,20,24", "--no-curves"] + ACROSS_MIDNIGHT, 50.0),
        ("assign-midnight", ["assign", "--layout", "chara-mirc-x", "--resolution", "190"] + ACROSS_MIDNIGHT, 190.0),
        ("evaluate-one-snapshot", ["evaluate", "--layout", "mroi-fourier", "--no-curves", "--array", "mroi",
                                   "--telescopes", "W0,N1,S1", "--target", "ld:3:0.2", "--ra", "12.5",
                                   "--declination", "-10", "--hour-angles", "0"], 50.0),
    ]:
        path = os.path.join(folder, name + ".fits")
        run([binary] + command + TINY + ["--oifits", path])
        files[name] = (path, resolution)
    return files


def observer_checks(name, path, resolution):
    """What oitools does not check but an observer relies on."""
    from astropy.io import fits

    problems = []
    with fits.open(path) as hdul:
        head = hdul[0].header
        if resolution is not None:
            if head.get("SPEC_RES") != resolution:
                problems.append("SPEC_RES is %r, not --resolution %r" % (head.get("SPEC_RES"), resolution))
            if "SIMULATED" not in head.get("OBSTECH", ""):
                problems.append("OBSTECH '%s' does not say the data are simulated" % head.get("OBSTECH"))
            floor = head.get("V2ERRFLR")
            least = min(float(v) for h in hdul if h.header.get("EXTNAME") == "OI_VIS2" for v in h.data["VIS2ERR"].ravel())
            if floor is None or not least >= floor > 0:
                problems.append("VIS2ERR reaches %r below the stated floor V2ERRFLR %r" % (least, floor))
            t3 = [h for h in hdul if h.header.get("EXTNAME") == "OI_T3"]
            if not t3:
                problems.append("no OI_T3 table (closure phases) beside OI_VIS2")
            for key, column in (("T3PERFLR", "T3PHIERR"), ("T3AERFLR", "T3AMPERR")):
                floor = head.get(key)
                least = min((float(v) for h in t3 for v in h.data[column].ravel()), default=None)
                if floor is None or least is None or not least >= floor > 0:
                    problems.append("%s reaches %r below the stated floor %s %r" % (column, least, key, floor))
        if name.endswith("midnight"):
            start, end = head["MJD-OBS"], head["MJD-END"]
            track = 6.0 / SIDEREAL_RATE / 24.0
            if abs((end - start) - track) > 1e-9:
                problems.append("MJD-END - MJD-OBS is %.6f h, not the track's %.6f h" % ((end - start) * 24, track * 24))
            if math.floor(end) != math.floor(start) + 1:
                problems.append("the track does not run into the next UTC date (MJD %r to %r)" % (start, end))
            if head["NUM_CHAN"] != 3:
                problems.append("NUM_CHAN is %r, not 3" % head["NUM_CHAN"])
    return problems


def broken_copies(path, folder):
    """rule -> a copy of the file with one fault that rule must report."""
    import numpy
    from astropy.io import fits

    def table(hdul, extname):
        return next(h for h in hdul if h.header.get("EXTNAME") == extname)

    faults = {
        "GENERIC_COL_ERR_FIX": lambda h: table(h, "OI_VIS2").data["VIS2ERR"].__setitem__((0, 0), 0.0),
        "GENERIC_COL_VAL_POSITIVE": lambda h: table(h, "OI_WAVELENGTH").data["EFF_BAND"].__setitem__(0, 0.0),
        "OI_TARGET_COORD": lambda h: [table(h, "OI_TARGET").data[c].__setitem__(0, 0.0) for c in ("RAEP0", "DECEP0")],
        "MJD_MONOTONIC": lambda h: table(h, "OI_VIS2").data["MJD"].__setitem__(-1, table(h, "OI_VIS2").data["MJD"][0] - 0.5),
        "GENERIC_DATE_OBS_STANDARD": lambda h: h[0].header.__setitem__("DATE-OBS", "2027-02-30"),
        "TIME_ZERO": lambda h: table(h, "OI_VIS2").data["TIME"].__setitem__(0, 79200.0),
        "MJD_KEYWORDS": lambda h: h[0].header.__setitem__("MJD-END", h[0].header["MJD-END"] - 22.9 / 24),
        "SPEC_RES": lambda h: table(h, "OI_WAVELENGTH").data["EFF_BAND"].__setitem__(0, numpy.float32(1e-9)),
        "GENERIC_MJD_RANGE": lambda h: table(h, "OI_VIS2").data["MJD"].__setitem__(-1, 2e5),
    }
    out = {}
    for rule, fault in faults.items():
        broken = os.path.join(folder, "broken-%s.fits" % rule)
        with fits.open(path) as hdul:
            fault(hdul)
            hdul.writeto(broken, output_verify="silentfix", checksum=False)
        out[rule] = broken
    return out


def main(argv):
    import check_oifits

    status = check_oifits.test_arguments(argv, ["PUPILXT_BINARY", "PUPILXT_TESTS"], "test_oitools_rules.py")
    if status is not None:
        return status
    import oitools_rules

    failures = []
    with tempfile.TemporaryDirectory(prefix="pupilxt-oitools-") as folder:
        files = write_files(argv[0], argv[1], folder)
        for name, (path, resolution) in files.items():
            problems = oitools_rules.check(path) + observer_checks(name, path, resolution)
            failures += ["%s: %s" % (name, p) for p in problems]
            print("%s: %s" % (name, "%d problems" % len(problems) if problems else "every rule holds"))
        for rule, broken in broken_copies(files["assign-midnight"][0], folder).items():
            found = oitools_rules.check(broken)
            if not any(p.startswith(rule + ":") for p in found):
                failures.append("the rule %s did not catch its fault (found: %s)" % (rule, found))
    for f in failures:
        print("FAIL: " + f)
    if failures:
        return 1
    print("ok: %d files pass oitools' rules; each of 9 rules catches its fault" % len(files))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
