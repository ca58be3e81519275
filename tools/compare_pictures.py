#!/usr/bin/python3
"""Compare two folders of --save-images FITS pictures (before and after a change), file by file.

Run:  /usr/bin/python3 tools/compare_pictures.py BEFORE_DIR AFTER_DIR [BEFORE_DIR2 AFTER_DIR2 ...]

For every FITS file of BEFORE (the same name must exist in AFTER) it prints whether the data array
is bit-identical, else the largest difference relative to the array's peak |value| and the largest
relative difference of the pixels above 1e-3 of the peak; then the header cards added, removed or
changed (CHECKSUM/DATE aside). Exit status 1 when a file is missing, a shape differs or a header
card was removed or changed (an added card is what a new key looks like), else 0.
"""
import os
import sys

import numpy as np
from astropy.io import fits

SKIPPED_CARDS = {"CHECKSUM", "DATASUM", "DATE"}


def cards(header):
    return {k: (header[k], header.comments[k]) for k in header if k and k not in SKIPPED_CARDS}


def compare_file(before, after):
    failed = False
    with fits.open(before) as a, fits.open(after) as b:
        x, y = a[0].data, b[0].data
        if x.shape != y.shape:
            print("  %s: shape %s -> %s" % (os.path.basename(before), x.shape, y.shape))
            return True
        same_nan = np.array_equal(np.isnan(x), np.isnan(y))
        if same_nan and x.tobytes() == y.tobytes():
            verdict = "data bit-identical"
        else:
            finite = ~np.isnan(x) & ~np.isnan(y)
            xf, yf = x[finite].astype(np.float64), y[finite].astype(np.float64)
            peak = np.max(np.abs(xf)) if xf.size else 0.0
            diff = np.abs(xf - yf)
            bright = np.abs(xf) > 1e-3 * peak
            rel_bright = np.max(diff[bright] / np.abs(xf[bright])) if bright.any() else 0.0
            verdict = "data differ: max |diff| / peak %.3g, max relative diff above 1e-3 peak %.3g, NaN pattern %s" % (
                np.max(diff) / peak if peak > 0 else np.max(diff), rel_bright, "same" if same_nan else "DIFFERS")
            failed = failed or not same_nan
        ca, cb = cards(a[0].header), cards(b[0].header)
        added = sorted(set(cb) - set(ca))
        removed = sorted(set(ca) - set(cb))
        changed = sorted(k for k in set(ca) & set(cb) if ca[k] != cb[k])
        print("  %s: %s; cards added %s, removed %s, changed %s" % (
            os.path.basename(before), verdict, added or "none", removed or "none", changed or "none"))
        return failed or bool(removed) or bool(changed)


def main(arguments):
    if len(arguments) < 2 or len(arguments) % 2:
        raise SystemExit(__doc__)
    failed = False
    for before_dir, after_dir in zip(arguments[::2], arguments[1::2]):
        print("%s -> %s" % (before_dir, after_dir))
        for name in sorted(os.listdir(before_dir)):
            if not name.endswith(".fits"):
                continue
            other = os.path.join(after_dir, name)
            if not os.path.exists(other):
                print("  %s: missing after" % name)
                failed = True
                continue
            failed = compare_file(os.path.join(before_dir, name), other) or failed
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
