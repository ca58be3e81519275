#!/usr/bin/python3
"""`pupilxt evaluate --array --target --oifits`: the file is valid OIFITS 2 (check_oifits.py,
astropy) and its V^2 are the JSON's calibrated and true V^2, row per baseline and hour angle,
wavelengths as channels; its OI_T3 closure phases (a binary: a closure-phase signal) are the
JSON's calibrated and true ones, row per triangle and hour angle, T3PHIERR > 0 and at least
the floor its header states (T3PERFLR).

    test_cli_oifits.py PUPILXT_BINARY
"""
import json
import os
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))


def main():
    try:
        import check_oifits
        import astropy  # noqa: F401
    except ImportError:
        print("skipped: python3-astropy missing")
        return 0
    binary = sys.argv[1]
    with tempfile.TemporaryDirectory() as tmp:
        out_json, out_fits = os.path.join(tmp, "e.json"), os.path.join(tmp, "e.fits")
        subprocess.run([binary, "evaluate", "--layout", "0,2,9,14,20,24", "--array", "chara", "--target", "binary:3:40:0.4:0.5",
                        "--ra", "5", "--declination", "30", "--hour-angles", "-2:2:3", "--wavelengths", "1.55,1.65,1.75",
                        "--pupil-px", "24", "--realisations", "100", "--bins", "4", "--no-curves", "--quiet",
                        "--json", out_json, "--oifits", out_fits], check=True)
        doc = json.load(open(out_json))
        from astropy.io import fits
        floor = fits.getheader(out_fits)["V2ERRFLR"]
        snapshots = doc["calibrated"]["snapshots"]
        channels = 3
        tables = {"PUPILXT": ([], []), "PUPILXT_TRUE": ([], [])}
        t3phi = {"PUPILXT": [], "PUPILXT_TRUE": []}
        for h in range(0, len(snapshots), channels):
            for t in range(len(snapshots[h]["triangles"])):
                row = [snapshots[h + w]["triangles"][t] for w in range(channels)]
                t3phi["PUPILXT"].append([x["closure_phase_calibrated_deg"] for x in row])
                t3phi["PUPILXT_TRUE"].append([x["closure_phase_true_deg"] for x in row])
            for b in range(len(snapshots[h]["baselines"])):
                row = [snapshots[h + w]["baselines"][b] for w in range(channels)]
                tables["PUPILXT"][0].append([x["v2_calibrated"] for x in row])
                # VIS2ERR is floored (V2ERRFLR): a zero error would weigh infinitely in a fit.
                tables["PUPILXT"][1].append([max(x["v2_calibrated_stderr"], floor) for x in row])
                tables["PUPILXT_TRUE"][0].append([x["v2_true"] for x in row])
                tables["PUPILXT_TRUE"][1].append([floor] * channels)
        expected = {"arrname": "chara", "eff_wave": [1.55e-6, 1.65e-6, 1.75e-6],
                    "tables": [{"insname": k, "vis2": v[0], "vis2_err": v[1], "t3phi": t3phi[k]} for k, v in tables.items()]}
        problems = check_oifits.check(out_fits, expected)
        triangles = len(snapshots[0]["triangles"])
        if triangles != 20 or len(t3phi["PUPILXT"]) != triangles * len(snapshots) // channels:
            problems.append("%d triangles, %d T3 rows: expected 20 triangles of 6 beams x hour angles" % (triangles, len(t3phi["PUPILXT"])))
        if max(abs(x) for row in t3phi["PUPILXT_TRUE"] for x in row) < 1:
            problems.append("the binary's true closure phases are all below 1 deg: no closure-phase signal to test")
        with fits.open(out_fits) as hdul:
            phi_floor = hdul[0].header["T3PERFLR"]
            for hdu in hdul[1:]:
                if hdu.header.get("EXTNAME") == "OI_T3" and not (phi_floor > 0 and (hdu.data["T3PHIERR"] >= phi_floor).all()):
                    problems.append("OI_T3 '%s': a T3PHIERR below the floor T3PERFLR = %r" % (hdu.header["INSNAME"], phi_floor))
        for p in problems:
            print(p)
        if problems:
            return 1
        rows = len(tables["PUPILXT"][0])
        print(f"ok: {out_fits} is OIFITS 2 with {rows} V2 rows and {len(t3phi['PUPILXT'])} T3 rows x {channels} channels equal to the JSON")
    return 0


if __name__ == "__main__":
    sys.exit(main())
