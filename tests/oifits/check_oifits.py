#!/usr/bin/python3
"""Checks that a file is valid OIFITS version 2 (Duvert, Young & Hummel 2017, A&A 597, A8).

    check_oifits.py FILE [--json EXPECTED.json]

Reads FILE with astropy (Debian: python3-astropy) and checks, as the standard tabulates them:

- the primary HDU: no data, CONTENT = 'OIFITS2', the mandatory keywords (ORIGIN, DATE, DATE-OBS,
  TELESCOP, INSTRUME, OBSERVER, OBJECT, INSMODE) present and not blank;
- OI_TARGET (exactly one), OI_ARRAY, OI_WAVELENGTH, OI_VIS2 (at least one) and OI_T3 (any): OI_REVN = 2, the
  mandatory keywords of each (ARRNAME, FRAME, ARRAYX/Y/Z, INSNAME, DATE-OBS, ...), every mandatory
  column with its TFORM letter, its repeat count (NWAVE for the per-wavelength columns; at least
  the standard's width for character columns, which may be wider) and its TUNIT;
- the cross references: each OI_VIS2 names an OI_ARRAY (ARRNAME) and an OI_WAVELENGTH (INSNAME),
  each of them unique; TARGET_ID exists in OI_TARGET; STA_INDEX exists in the OI_ARRAY;
- the values: TARGET_ID and STA_INDEX >= 1 and unique, EFF_WAVE > 0, VIS2DATA finite, VIS2ERR
  finite and >= 0, FRAME, FOVTYPE and CATEGORY among the allowed words; CHECKSUM/DATASUM, where
  present, right.

With --json it also compares the numbers with EXPECTED.json, one of:

    {"insname": "PUPILXT", "vis2": [[...per wavelength...] per row], "vis2_err": [[...]]}

for a single OI_VIS2 table, or

    {"target": "HD 1", "arrname": "CHARA", "eff_wave": [...], "eff_band": [...],
     "tables": [{"insname": ..., "vis2": [[...]], "vis2_err": [[...]],
                 "mjd": [...], "ucoord": [...], "vcoord": [...], "sta_index": [[1, 2], ...]}, ...]}

where every key but "insname", "vis2" and "vis2_err" is optional; "tables" must list every
OI_VIS2 table of the file. A table may also give "t3phi", "t3amp" ([[...per wavelength...] per
row]) and "t3_sta_index": its OI_T3 table (same INSNAME) must hold them. Doubles must agree to 1e-12 relative; EFF_WAVE and EFF_BAND, stored in
single precision, must equal the expected values rounded to single precision.

Problems name the HDU as astropy counts them (the primary HDU is 0). Exit status 0 with a
one-line summary when the file is fine; 1 with every problem, one a line; 2 when the file cannot
be read or python3-astropy is missing. As a module: check(path, expected=None) returns the list
of problems (empty when the file is fine).
"""

import json
import math
import sys
import warnings

# What the standard allows as TUNITn for each kind of quantity (the spellings the JMMC OIFITS
# validator accepts; "" = no unit).
UNITS = {
    "": {""},
    "m": {"m", "meter", "meters"},
    "deg": {"deg", "degree", "degrees"},
    "s": {"s", "sec", "second", "seconds"},
    "day": {"day", "days"},
    "yr": {"yr", "year", "years"},
    "m/s": {"m/s", "m / s", "meters per second", "meters/second", "meters / second"},
    "deg/yr": {"deg/yr", "deg/year", "deg / year", "deg / yr"},
    "arcsec": {"arcsec", "as", "arcsecond", "arcseconds"},
}

# Mandatory columns per table: (name, TFORM letter, repeat, unit). repeat: an int (exact), "A>=n"
# (a character column at least n wide) or "NWAVE".
COLUMNS = {
    "OI_TARGET": [
        ("TARGET_ID", "I", 1, ""), ("TARGET", "A", "A>=16", ""), ("RAEP0", "D", 1, "deg"),
        ("DECEP0", "D", 1, "deg"), ("EQUINOX", "E", 1, "yr"), ("RA_ERR", "D", 1, "deg"),
        ("DEC_ERR", "D", 1, "deg"), ("SYSVEL", "D", 1, "m/s"), ("VELTYP", "A", "A>=8", ""),
        ("VELDEF", "A", "A>=8", ""), ("PMRA", "D", 1, "deg/yr"), ("PMDEC", "D", 1, "deg/yr"),
        ("PMRA_ERR", "D", 1, "deg/yr"), ("PMDEC_ERR", "D", 1, "deg/yr"), ("PARALLAX", "E", 1, "deg"),
        ("PARA_ERR", "E", 1, "deg"), ("SPECTYP", "A", "A>=16", ""),
    ],
    "OI_ARRAY": [
        ("TEL_NAME", "A", "A>=16", ""), ("STA_NAME", "A", "A>=16", ""), ("STA_INDEX", "I", 1, ""),
        ("DIAMETER", "E", 1, "m"), ("STAXYZ", "D", 3, "m"), ("FOV", "D", 1, "arcsec"),
        ("FOVTYPE", "A", "A>=6", ""),
    ],
    "OI_WAVELENGTH": [("EFF_WAVE", "E", 1, "m"), ("EFF_BAND", "E", 1, "m")],
    "OI_VIS2": [
        ("TARGET_ID", "I", 1, ""), ("TIME", "D", 1, "s"), ("MJD", "D", 1, "day"), ("INT_TIME", "D", 1, "s"),
        ("VIS2DATA", "D", "NWAVE", ""), ("VIS2ERR", "D", "NWAVE", ""), ("UCOORD", "D", 1, "m"),
        ("VCOORD", "D", 1, "m"), ("STA_INDEX", "I", 2, ""), ("FLAG", "L", "NWAVE", ""),
    ],
    "OI_T3": [
        ("TARGET_ID", "I", 1, ""), ("TIME", "D", 1, "s"), ("MJD", "D", 1, "day"), ("INT_TIME", "D", 1, "s"),
        ("T3AMP", "D", "NWAVE", ""), ("T3AMPERR", "D", "NWAVE", ""), ("T3PHI", "D", "NWAVE", "deg"),
        ("T3PHIERR", "D", "NWAVE", "deg"), ("U1COORD", "D", 1, "m"), ("V1COORD", "D", 1, "m"),
        ("U2COORD", "D", 1, "m"), ("V2COORD", "D", 1, "m"), ("STA_INDEX", "I", 3, ""), ("FLAG", "L", "NWAVE", ""),
    ],
}
# The data tables (OI_VIS2, OI_T3): their values finite, their errors finite and >= 0.
DATA_COLUMNS = {"OI_VIS2": (["VIS2DATA"], ["VIS2ERR"]), "OI_T3": (["T3AMP", "T3PHI"], ["T3AMPERR", "T3PHIERR"])}
# Optional columns checked when present.
OPTIONAL_COLUMNS = {"OI_TARGET": [("CATEGORY", "A", "A>=3", "")]}

# Mandatory keywords per table besides EXTNAME and OI_REVN: name -> "str" or "float".
KEYWORDS = {
    "OI_TARGET": {},
    "OI_ARRAY": {"ARRNAME": "str", "FRAME": "str", "ARRAYX": "float", "ARRAYY": "float", "ARRAYZ": "float"},
    "OI_WAVELENGTH": {"INSNAME": "str"},
    "OI_VIS2": {"DATE-OBS": "str", "ARRNAME": "str", "INSNAME": "str"},
    "OI_T3": {"DATE-OBS": "str", "ARRNAME": "str", "INSNAME": "str"},
}
PRIMARY_KEYWORDS = ["ORIGIN", "DATE", "DATE-OBS", "CONTENT", "TELESCOP", "INSTRUME", "OBSERVER", "OBJECT", "INSMODE"]
RELATIVE = 1e-12


def _parse_tform(tform):
    """'3D' -> (3, 'D'); 'D' -> (1, 'D'); '16A' -> (16, 'A')."""
    text = tform.strip().upper()
    digits = ""
    while text and text[0].isdigit():
        digits, text = digits + text[0], text[1:]
    return (int(digits) if digits else 1), text[:1]


def _close(value, expected):
    value, expected = float(value), float(expected)
    return value == expected or abs(value - expected) <= RELATIVE * max(abs(value), abs(expected))


def _check_columns(hdu, name, where, nwave, problems):
    header = hdu.header
    present = {}
    for i in range(1, int(header.get("TFIELDS", 0)) + 1):
        present[str(header.get("TTYPE%d" % i, "")).strip().upper()] = i
    specs = [(spec, True) for spec in COLUMNS[name]] + [(spec, False) for spec in OPTIONAL_COLUMNS.get(name, [])]
    for (column, letter, repeat, unit), mandatory in specs:
        if column not in present:
            if mandatory:
                problems.append("%s: mandatory column %s missing" % (where, column))
            continue
        i = present[column]
        tform = str(header.get("TFORM%d" % i, ""))
        count, got = _parse_tform(tform)
        if got != letter:
            problems.append("%s: column %s has TFORM '%s', the standard says type %s" % (where, column, tform, letter))
        if repeat == "NWAVE":
            if nwave is not None and count != nwave:
                problems.append("%s: column %s has TFORM '%s', NWAVE of its OI_WAVELENGTH is %d"
                                % (where, column, tform, nwave))
        elif isinstance(repeat, str):
            least = int(repeat[3:])
            if count < least:
                problems.append("%s: column %s has TFORM '%s', the standard says at least %dA"
                                % (where, column, tform, least))
        elif count != repeat:
            problems.append("%s: column %s has TFORM '%s', the standard says %d%s" % (where, column, tform, repeat, letter))
        got_unit = str(header.get("TUNIT%d" % i, "")).strip()
        if got_unit not in UNITS[unit]:
            problems.append("%s: column %s has TUNIT '%s', the standard says '%s'" % (where, column, got_unit, unit))


def _check_keywords(hdu, name, where, problems):
    header = hdu.header
    revn = header.get("OI_REVN")
    if not isinstance(revn, int) or isinstance(revn, bool) or revn != 2:
        problems.append("%s: OI_REVN is %r, OIFITS 2 tables have OI_REVN = 2" % (where, revn))
    for key, kind in KEYWORDS[name].items():
        value = header.get(key)
        if value is None:
            problems.append("%s: mandatory keyword %s missing" % (where, key))
        elif kind == "str" and (not isinstance(value, str) or not value.strip()):
            problems.append("%s: keyword %s must be a non-blank string, is %r" % (where, key, value))
        elif kind == "float" and (isinstance(value, (bool, str)) or not math.isfinite(float(value))):
            problems.append("%s: keyword %s must be a finite number, is %r" % (where, key, value))


def _text(value):
    if isinstance(value, bytes):
        value = value.decode("ascii", "replace")
    return str(value).rstrip()


def _compare_list(where, got, expected, problems, single=False):
    got = [float(v) for v in got]
    expected = [float(v) for v in expected]
    if len(got) != len(expected):
        problems.append("%s: %d values, expected %d" % (where, len(got), len(expected)))
        return
    import numpy
    for i, (g, e) in enumerate(zip(got, expected)):
        ok = g == float(numpy.float32(e)) if single else _close(g, e)
        if not ok:
            problems.append("%s[%d]: %r, expected %r" % (where, i, g, e))


def _compare_t3(hdu, table, problems):
    """The OI_T3 table of one INSNAME against the expected "t3phi", "t3amp", "t3_sta_index"."""
    keys = [k for k in ("t3phi", "t3amp", "t3_sta_index") if k in table]
    if not keys:
        return
    where = "OI_T3 '%s'" % table["insname"]
    if hdu is None:
        problems.append("expected an OI_T3 table with INSNAME '%s': there is none" % table["insname"])
        return
    data = hdu.data
    rows = len(table[keys[0]])
    if len(data) != rows:
        problems.append("%s: %d rows, expected %d" % (where, len(data), rows))
        return
    for r in range(rows):
        for key, column in (("t3phi", "T3PHI"), ("t3amp", "T3AMP")):
            if key in table:
                _compare_list("%s %s row %d" % (where, column, r), data[column][r].ravel(), table[key][r], problems)
        if "t3_sta_index" in table:
            got = [int(v) for v in data["STA_INDEX"][r]]
            if got != [int(v) for v in table["t3_sta_index"][r]]:
                problems.append("%s STA_INDEX row %d: %s, expected %s" % (where, r, got, table["t3_sta_index"][r]))


def _compare(fits_tables, expected, problems):
    """Compares the OI_VIS2 tables (and what else EXPECTED gives) with EXPECTED."""
    tables = expected["tables"] if "tables" in expected else [expected]
    vis2 = {_text(h.header.get("INSNAME", "")): h for h in fits_tables["OI_VIS2"]}
    t3 = {_text(h.header.get("INSNAME", "")): h for h in fits_tables["OI_T3"]}
    waves = {_text(h.header.get("INSNAME", "")): h for h in fits_tables["OI_WAVELENGTH"]}
    if "tables" in expected and sorted(vis2) != sorted(t["insname"] for t in tables):
        problems.append("expected OI_VIS2 tables %s, the file has %s" % (sorted(t["insname"] for t in tables), sorted(vis2)))
    for table in tables:
        name = table["insname"]
        if name not in vis2:
            problems.append("expected an OI_VIS2 table with INSNAME '%s': there is none" % name)
            continue
        data = vis2[name].data
        where = "OI_VIS2 '%s'" % name
        if len(data) != len(table["vis2"]):
            problems.append("%s: %d rows, expected %d" % (where, len(data), len(table["vis2"])))
            continue
        for r in range(len(data)):
            _compare_list("%s VIS2DATA row %d" % (where, r), data["VIS2DATA"][r].ravel(), table["vis2"][r], problems)
            _compare_list("%s VIS2ERR row %d" % (where, r), data["VIS2ERR"][r].ravel(), table["vis2_err"][r], problems)
            if "sta_index" in table:
                got = [int(v) for v in data["STA_INDEX"][r]]
                if got != [int(v) for v in table["sta_index"][r]]:
                    problems.append("%s STA_INDEX row %d: %s, expected %s" % (where, r, got, table["sta_index"][r]))
        _compare_t3(t3.get(name), table, problems)
        for key, column in (("mjd", "MJD"), ("ucoord", "UCOORD"), ("vcoord", "VCOORD")):
            if key in table:
                _compare_list("%s %s" % (where, column), data[column], table[key], problems)
        if name in waves:
            for key, column in (("eff_wave", "EFF_WAVE"), ("eff_band", "EFF_BAND")):
                if key in expected:
                    _compare_list("OI_WAVELENGTH '%s' %s" % (name, column), waves[name].data[column], expected[key],
                                  problems, single=True)
    if "target" in expected and fits_tables["OI_TARGET"]:
        got = [_text(t) for t in fits_tables["OI_TARGET"][0].data["TARGET"]]
        if got != [expected["target"]]:
            problems.append("OI_TARGET TARGET: %s, expected ['%s']" % (got, expected["target"]))
    if "arrname" in expected:
        got = sorted(_text(h.header.get("ARRNAME", "")) for h in fits_tables["OI_ARRAY"])
        if got != [expected["arrname"]]:
            problems.append("OI_ARRAY ARRNAME: %s, expected ['%s']" % (got, expected["arrname"]))


def check(path, expected=None):
    """The problems of the OIFITS 2 file at `path` (a list of lines; empty when it is valid).

    `expected`: None, or the numbers it must hold (a dict as described in the module's docstring,
    or the path of such a JSON file)."""
    from astropy.io import fits

    if isinstance(expected, str):
        with open(expected) as handle:
            expected = json.load(handle)
    problems = []
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        with fits.open(path, checksum=True, memmap=False) as hdul:
            hdul.verify("silentfix+warn")
            _check_file(hdul, expected, problems)
    for w in caught:
        problems.append("astropy: %s" % w.message)
    return problems


def _head(name, number, hdu, key, seen, problems, nwave=None):
    """Checks the keywords and columns of table `name` (HDU `number`); returns where it is (for
    messages) and its KEY (ARRNAME, INSNAME), which must not be in `seen` yet."""
    label = _text(hdu.header.get(key, "")) if key else ""
    place = "HDU %d (%s%s)" % (number, name, " '%s'" % label if label else "")
    _check_keywords(hdu, name, place, problems)
    _check_columns(hdu, name, place, nwave, problems)
    if key and label in seen:
        problems.append("%s: a second %s with %s '%s'" % (place, name, key, label))
    return place, label


def _indices(hdu, column, place, problems):
    """The set of an index column's values (TARGET_ID, STA_INDEX), each >= 1 and unique."""
    if column not in hdu.columns.names:
        return set()
    index = [int(v) for v in hdu.data[column]]
    if any(v < 1 for v in index) or len(set(index)) != len(index):
        problems.append("%s: %s %s, each must be >= 1 and unique" % (place, column, index))
    return set(index)


def _words(hdu, column, allowed, place, problems):
    """A character column, when present, holds only the `allowed` words."""
    if column in hdu.columns.names:
        bad = sorted({_text(v) for v in hdu.data[column]} - set(allowed))
        if bad:
            problems.append("%s: %s %s, the standard allows %s" % (place, column, bad, " or ".join(allowed)))


def _check_data(name, number, hdu, waves, arrays, targets, problems):
    """One OI_VIS2 or OI_T3 table: its head, its cross references and its values."""
    insname = _text(hdu.header.get("INSNAME", ""))
    arrname = _text(hdu.header.get("ARRNAME", ""))
    place, _ = _head(name, number, hdu, "INSNAME", {}, problems, waves.get(insname))
    if insname not in waves:
        problems.append("%s: INSNAME '%s' names no OI_WAVELENGTH table" % (place, insname))
    if arrname not in arrays:
        problems.append("%s: ARRNAME '%s' names no OI_ARRAY table" % (place, arrname))
    names = hdu.columns.names
    data = hdu.data
    if data is None or len(data) == 0:
        return
    if "TARGET_ID" in names:
        missing = sorted({int(v) for v in data["TARGET_ID"]} - targets)
        if missing:
            problems.append("%s: TARGET_ID %s not in OI_TARGET" % (place, missing))
    if "STA_INDEX" in names and arrname in arrays:
        missing = sorted({int(v) for row in data["STA_INDEX"] for v in row} - arrays[arrname])
        if missing:
            problems.append("%s: STA_INDEX %s not in OI_ARRAY '%s'" % (place, missing, arrname))
    values, errors = DATA_COLUMNS[name]
    for column in values:
        if column in names:
            bad = sum(1 for row in data[column] for v in row.ravel() if not math.isfinite(v))
            if bad:
                problems.append("%s: %d %s values are not finite" % (place, bad, column))
    for column in errors:
        if column in names:
            bad = sum(1 for row in data[column] for v in row.ravel() if not (math.isfinite(v) and v >= 0))
            if bad:
                problems.append("%s: %d %s values are not finite and >= 0" % (place, bad, column))


def _check_file(hdul, expected, problems):
    from astropy.io import fits

    primary = hdul[0].header
    if hdul[0].data is not None or primary.get("NAXIS", 0) != 0:
        problems.append("primary HDU: holds data (NAXIS = %r), OIFITS puts everything in tables" % primary.get("NAXIS"))
    if primary.get("EXTEND") is not True:
        problems.append("primary HDU: EXTEND = T missing")
    for key in PRIMARY_KEYWORDS:
        value = primary.get(key)
        if not isinstance(value, str) or not value.strip():
            problems.append("primary HDU: mandatory keyword %s %s" % (key, "missing" if value is None else "blank"))
    if primary.get("CONTENT") != "OIFITS2":
        problems.append("primary HDU: CONTENT is %r, must be 'OIFITS2'" % primary.get("CONTENT"))

    tables = {name: [] for name in COLUMNS}
    for number, hdu in enumerate(hdul[1:], start=1):
        name = _text(hdu.header.get("EXTNAME", ""))
        if name in tables:
            if not isinstance(hdu, fits.BinTableHDU):
                problems.append("HDU %d (%s): not a binary table" % (number, name))
                continue
            tables[name].append((number, hdu))
    if len(tables["OI_TARGET"]) != 1:
        problems.append("%d OI_TARGET tables, the standard requires exactly one" % len(tables["OI_TARGET"]))
    if not tables["OI_VIS2"]:
        problems.append("no OI_VIS2 table")

    arrays, waves, targets = {}, {}, set()
    for number, hdu in tables["OI_ARRAY"]:
        place, arrname = _head("OI_ARRAY", number, hdu, "ARRNAME", arrays, problems)
        frame = _text(hdu.header.get("FRAME", ""))
        if frame not in ("GEOCENTRIC", "SKY"):
            problems.append("%s: FRAME '%s', the standard allows GEOCENTRIC or SKY" % (place, frame))
        arrays[arrname] = _indices(hdu, "STA_INDEX", place, problems)
        _words(hdu, "FOVTYPE", ("FWHM", "RADIUS"), place, problems)
    for number, hdu in tables["OI_WAVELENGTH"]:
        place, insname = _head("OI_WAVELENGTH", number, hdu, "INSNAME", waves, problems)
        waves[insname] = len(hdu.data) if hdu.data is not None else 0
        if waves[insname] == 0:
            problems.append("%s: no wavelengths" % place)
        if "EFF_WAVE" in hdu.columns.names and not all(math.isfinite(v) and v > 0 for v in hdu.data["EFF_WAVE"]):
            problems.append("%s: EFF_WAVE must be finite and > 0" % place)
    for number, hdu in tables["OI_TARGET"]:
        place, _ = _head("OI_TARGET", number, hdu, None, {}, problems)
        targets |= _indices(hdu, "TARGET_ID", place, problems)
        _words(hdu, "CATEGORY", ("SCI", "CAL"), place, problems)
    for name in DATA_COLUMNS:
        for number, hdu in tables[name]:
            _check_data(name, number, hdu, waves, arrays, targets, problems)

    if expected is not None:
        _compare({name: [hdu for _, hdu in found] for name, found in tables.items()}, expected, problems)


def summary(path):
    from astropy.io import fits

    with fits.open(path, memmap=False) as hdul:
        names = [_text(h.header.get("EXTNAME", "")) for h in hdul[1:]]
        rows = sum(len(h.data) for h in hdul[1:] if _text(h.header.get("EXTNAME", "")) == "OI_VIS2")
    return "%s: valid OIFITS 2 (%s; %d V^2 rows)" % (path, ", ".join(names), rows)


def test_arguments(argv, names, program):
    """The ctest drivers' start: None to go on; else the exit status, after the usage line (wrong
    argument count, 2) or ctest's skip line (python3-astropy missing, 0)."""
    if len(argv) != len(names):
        print("usage: %s %s" % (program, " ".join(names)), file=sys.stderr)
        return 2
    try:
        import astropy.io.fits  # noqa: F401
    except ImportError:
        print("skipped: python3-astropy missing")
        return 0
    return None


def main(argv):
    import argparse

    parser = argparse.ArgumentParser(description="Check that a file is valid OIFITS 2 (A&A 597, A8).")
    parser.add_argument("file")
    parser.add_argument("--json", help="the numbers the file must hold (see the module's docstring)")
    args = parser.parse_args(argv)
    try:
        import astropy.io.fits  # noqa: F401
    except ImportError:
        print("check_oifits: python3-astropy missing (apt-get install python3-astropy)", file=sys.stderr)
        return 2
    try:
        problems = check(args.file, args.json)
    except (OSError, ValueError) as error:
        print("%s: cannot be read as FITS: %s" % (args.file, error), file=sys.stderr)
        return 2
    if problems:
        for p in problems:
            print(p)
        return 1
    print(summary(args.file) + (", numbers as expected" if args.json else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
