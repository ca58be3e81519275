#!/usr/bin/env python3
"""The input files' JSON Schemas (`pupilxt schema NAME`, made from the parameter tables) against
the files pupilxt ships and reads, against the program's own readers, and the docs' option tables
against `pupilxt schema --table NAME`.

usage: test_schemas.py PUPILXT SOURCE_DIR [PYTHONPATH of the module, optional]

Checks (each failure is listed, exit 1 if any):
 1. every schema is a valid draft 2020-12 schema (jsonschema's meta-schema check);
 2. every catalogue layout (layouts/*.json), array (arrays/*.json), the test fixtures' conditions,
    the golden documents' conditions and the docs' example files validate;
 3. agreement, key by key: for every plain numeric field of the condition, sampling and physical
    tables, the range's bounds and a value just outside them are judged alike by the schema and
    by the program's reader (the Python module's Condition/Sampling, `pupilxt conditions
    --config`), and an unknown key is refused by both;
 4. every `<!-- table:NAME -->` block in docs/*.md and README.md equals `pupilxt schema --table NAME`;
 5. the staged stubs (<PYTHONPATH>/pupilxt/__init__.pyi, written by the build from
    python/pupilxt/__init__.pyi and the tables) declare every attribute the module binds on
    Condition, Sampling and Detector, with the type the schema gives it, and the source stub
    states none of the tables' plain fields itself (its "# fields: NAME" lines stand for them);
    and the result classes bind python/attributes.json's attributes in its order with its
    docstrings, the staged stub declares them with its types, the source stub none (5b);
 6. the Python functions' keyword defaults against the tables';
 7. the telescope-path table's keys in the Python functions' `paths` and the CLI's flags.
"""
import ast
import inspect
import glob
import json
import math
import os
import re
import subprocess
import sys
import tempfile

import jsonschema

PUPILXT, SOURCE = sys.argv[1], sys.argv[2]
failures = []


def run(*args):
    return subprocess.run([PUPILXT, *args], capture_output=True, text=True)


def schema(name):
    out = run("schema", name)
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout)


def names():
    listing = run("schema").stdout.splitlines()
    return listing[0].split(":")[1].split(), listing[1].split(":")[1].split()


def validator(name):
    s = schema(name)
    jsonschema.Draft202012Validator.check_schema(s)
    return jsonschema.Draft202012Validator(s)


def accepts(v, document):
    return v.is_valid(document)


SCHEMAS, TABLES = names()
validators = {}
for n in SCHEMAS:
    try:
        validators[n] = validator(n)
    except jsonschema.SchemaError as e:
        failures.append(f"schema {n}: not a valid draft 2020-12 schema: {e.message}")
print(f"1. {len(validators)} schemas valid: {' '.join(validators)}")

# 2. Shipped and recorded files.
checked = 0
def expect_valid(name, path, document):
    global checked
    checked += 1
    errors = list(validators[name].iter_errors(document))
    if errors:
        failures.append(f"{path}: not a valid {name}: {errors[0].message} at {list(errors[0].absolute_path)}")

for path in sorted(glob.glob(os.path.join(SOURCE, "layouts", "*.json"))):
    expect_valid("layout", path, json.load(open(path)))
for path in sorted(glob.glob(os.path.join(SOURCE, "arrays", "*.json"))):
    expect_valid("array", path, json.load(open(path)))
for path in sorted(glob.glob(os.path.join(SOURCE, "tests", "fixtures", "*.json")) +
                   glob.glob(os.path.join(SOURCE, "tests", "golden", "*.json"))):
    document = json.load(open(path))
    if isinstance(document, dict) and isinstance(document.get("conditions"), list):
        expect_valid("conditions", path, {"conditions": document["conditions"]})
    if isinstance(document, dict) and isinstance(document.get("query"), dict) and "condition" in document["query"]:
        expect_valid("condition", path, document["query"]["condition"])
for path in sorted(glob.glob(os.path.join(SOURCE, "examples", "*.json"))):
    document = json.load(open(path))
    kind = "conditions" if isinstance(document, list) or "conditions" in document else None
    if kind:
        expect_valid(kind, path, document)
print(f"2. {checked} shipped and recorded documents checked")

# 3. Agreement with the program's readers, bound by bound.
sys.path.insert(0, sys.argv[3] if len(sys.argv) > 3 else os.path.join(os.path.dirname(PUPILXT), "python"))
import pupilxt  # noqa: E402

def program_condition(document):
    try:
        pupilxt.Condition(**document)
        return True
    except (ValueError, TypeError):
        return False

def program_sampling(document):
    try:
        if "bins" not in document and "realisations" in document:
            document = dict(document, bins=1)
        if "realisations" not in document and isinstance(document.get("bins"), int) and document["bins"] >= 1:
            document = dict(document, realisations=document["bins"])  # bins must divide realisations
        pupilxt.Sampling(**document)
        return True
    except (ValueError, TypeError):
        return False

def program_physical(document):
    with tempfile.NamedTemporaryFile("w", suffix=".json", delete=False) as f:
        json.dump(dict({"legs": [{"beam_diameter_m": 0.095, "length_per_beam_m": [100, 50]}]}, **document), f)
    try:
        return run("conditions", "--config", f.name).returncode == 0
    finally:
        os.unlink(f.name)

def probes(prop):
    """Values at and just beyond the bounds the property's schema states."""
    options = prop.get("anyOf", [prop])
    number = next((o for o in options if o.get("type") in ("number", "integer")), None)
    if number is None:
        return []
    integer = number["type"] == "integer"
    step = 1 if integer else 1e-9
    out = []
    for key, inside in (("minimum", True), ("maximum", True), ("exclusiveMinimum", False), ("exclusiveMaximum", False)):
        if key in number:
            bound = int(number[key]) if integer else number[key]  # JSON Schema counts 1.0 as an integer; pupilxt does not
            sign = -1 if "inimum" in key else 1
            beyond = bound + sign * step * max(1, abs(bound)) if not integer else bound + sign
            if inside:
                out.append(bound)
            else:
                out.append(bound - sign * step * max(1, abs(bound)) if not integer else bound - sign)
            out.append(beyond)
    return out

agreements = 0
def agree(name, defs_key, reader, wrap=lambda d: d):
    global agreements
    s = schema(name)
    properties = (s["$defs"][defs_key] if defs_key else s)["properties"]
    v = validators[name]
    for key, prop in properties.items():
        for value in probes(prop):
            document = {key: value}
            by_schema, by_program = accepts(v, wrap(document)), reader(document)
            agreements += 1
            if by_schema != by_program:
                failures.append(f"{name}.{key} = {value!r}: schema {'accepts' if by_schema else 'refuses'}, "
                                f"program {'accepts' if by_program else 'refuses'}")
    unknown = {"no_such_key": 1}
    agreements += 1
    if accepts(v, wrap(unknown)) or reader(unknown):
        failures.append(f"{name}: an unknown key is accepted")

agree("condition", "condition", program_condition)
sampling_keys = set(schema("config")["properties"]) - set(schema("condition")["$defs"]["condition"]["properties"])
agree("config", None, lambda d: program_sampling(d) if set(d) <= sampling_keys else program_condition(d))
agree("physical", "physical_conditions", program_physical,
      wrap=lambda d: dict({"legs": [{"beam_diameter_m": 0.095, "length_per_beam_m": [100, 50]}]}, **d))
print(f"3. {agreements} schema-versus-program judgements compared")

# 4. The docs' tables.
blocks = 0
for path in sorted(glob.glob(os.path.join(SOURCE, "docs", "*.md")) + [os.path.join(SOURCE, "README.md")]):
    text = open(path).read()
    for m in re.finditer(r"<!-- table:([a-z-]+) -->\n(.*?)<!-- /table -->", text, re.S):
        blocks += 1
        expected = run("schema", "--table", m.group(1)).stdout
        if m.group(2) != expected:
            failures.append(f"{path}: the table '{m.group(1)}' differs from `pupilxt schema --table {m.group(1)}` "
                            "(run tools/update_docs_tables.py)")
if blocks == 0:
    failures.append("no <!-- table:NAME --> block found in the docs")
print(f"4. {blocks} docs tables compared")

# 5. The stubs against the bound attributes and the schema's types.
PY_TYPE = {"number": "float", "integer": "int", "boolean": "bool", "string": "str", "array": "List[float]"}
def declared_attributes(path):
    stub = ast.parse(open(path).read())
    return {c.name: {a.target.id: ast.unparse(a.annotation) for a in c.body if isinstance(a, ast.AnnAssign)}
            for c in stub.body if isinstance(c, ast.ClassDef)}


declared = declared_attributes(os.path.join(os.path.dirname(pupilxt.__file__), "__init__.pyi"))
source_declared = declared_attributes(os.path.join(SOURCE, "python", "pupilxt", "__init__.pyi"))
config_properties = dict(schema("config")["properties"])
config_properties.update(schema("config")["properties"]["detector"].get("properties", {}))
attributes = 0
for cls, table in ((pupilxt.Condition, "condition"), (pupilxt.Sampling, "sampling"), (pupilxt.Detector, "detector")):
    for line in run("schema", "--stub", table).stdout.splitlines():
        key = line.strip().split(":")[0]
        if key in source_declared.get(cls.__name__, {}):
            failures.append(f"python/pupilxt/__init__.pyi: {cls.__name__}.{key} is stated by hand; its '# fields: "
                            f"{table}' line writes it")
    bound = {k for k, v in vars(cls).items() if isinstance(v, property)}
    for key in sorted(bound):
        attributes += 1
        if key not in declared.get(cls.__name__, {}):
            failures.append(f"__init__.pyi: {cls.__name__}.{key} is bound but not declared")
            continue
        options = config_properties.get(key, {})
        kind = next((o.get("type") for o in options.get("anyOf", [options]) if o.get("type")), None)
        if kind in PY_TYPE and declared[cls.__name__][key] != PY_TYPE[kind]:
            failures.append(f"__init__.pyi: {cls.__name__}.{key}: {declared[cls.__name__][key]}, the table says {PY_TYPE[kind]}")
    for key in declared.get(cls.__name__, {}):
        if key not in bound:
            failures.append(f"__init__.pyi: {cls.__name__}.{key} is declared but not bound")
print(f"5. {attributes} bound attributes checked against the stubs")

# 5b. The result classes' attributes, said once in python/attributes.json: the module binds exactly
# the data file's attributes of each class, in its order and with its docstrings; the staged stub
# declares each with the data file's type; the source stub states none of them itself.
def declared_members(path):
    stub = ast.parse(open(path).read())
    out = {}
    for c in stub.body:
        if isinstance(c, ast.ClassDef):
            members = {a.target.id: ast.unparse(a.annotation) for a in c.body if isinstance(a, ast.AnnAssign)}
            members.update({f.name: ast.unparse(f.returns) for f in c.body if isinstance(f, ast.FunctionDef)
                            and any(ast.unparse(d) == "property" for d in f.decorator_list)})
            out[c.name] = members
    return out


def unquoted(annotation):
    return ast.unparse(ast.parse(annotation.strip("\"'"), mode="eval"))


staged_members = declared_members(os.path.join(os.path.dirname(pupilxt.__file__), "__init__.pyi"))
source_members = declared_members(os.path.join(SOURCE, "python", "pupilxt", "__init__.pyi"))
results = 0
with open(os.path.join(SOURCE, "python", "attributes.json")) as f:
    classes = json.load(f)["classes"]
for name, entry in classes.items():
    if "attributes" not in entry:
        continue
    listed = [a["name"] for a in entry["attributes"]]
    bound = [k for k, v in vars(getattr(pupilxt, name)).items() if isinstance(v, property)]
    if bound != listed:
        failures.append(f"{name}: binds {bound}, python/attributes.json lists {listed}")
    for a in entry["attributes"]:
        results += 1
        doc = getattr(vars(getattr(pupilxt, name)).get(a["name"]), "__doc__", None)
        if doc != a["doc"]:
            failures.append(f"{name}.{a['name']}: docstring {doc!r}, python/attributes.json says {a['doc']!r}")
        declared_type = staged_members.get(name, {}).get(a["name"])
        if declared_type is None or unquoted(declared_type) != unquoted(a["type"]):
            failures.append(f"__init__.pyi: {name}.{a['name']}: {declared_type}, python/attributes.json says {a['type']}")
        if a["name"] in source_members.get(name, {}):
            failures.append(f"python/pupilxt/__init__.pyi: {name}.{a['name']} is stated by hand; python/attributes.json "
                            "writes it")
print(f"5b. {results} result attributes checked against python/attributes.json, the module and the stubs")

# 6. The Python functions' keyword defaults against the tables' defaults (one statement of each).
def table_defaults(name):
    out = {}
    for line in run("schema", "--table", name).stdout.splitlines():
        m = re.match(r"^\| `([a-z_0-9]+)` \|.*\(default ([^()]*)\) \|$", line)
        if m:
            out[m.group(1)] = m.group(2)
    return out


def same_default(python_value, text):
    try:
        return float(python_value) == float(text)
    except (TypeError, ValueError):
        return str(python_value) == text


keyword_checks = [(pupilxt.rank, "rank", ["top", "verify"]),
                  (pupilxt.assign, "assign", ["top", "exhaustive_beams", "restarts"]),
                  (pupilxt.conditions_from_physical, "physical",
                   ["telescope_diameter_m", "seeing_fwhm_arcsec", "r0_at_500nm_m", "seeing_factor", "wavelength_um",
                    "zenith_angle_deg"])]
defaults_checked = 0
for function, table, keys in keyword_checks:
    defaults = table_defaults(table)
    parameters = inspect.signature(function).parameters
    for key in keys:
        defaults_checked += 1
        if key not in defaults:
            failures.append(f"`pupilxt schema --table {table}` gives no default for {key}")
        elif parameters[key].default is inspect.Parameter.empty or not same_default(parameters[key].default, defaults[key]):
            failures.append(f"pupilxt.{function.__name__}({key}={parameters[key].default!r}): the table's default is {defaults[key]}")
print(f"6. {defaults_checked} Python keyword defaults checked against the tables")

# 7. The telescope-path table's keys reach the Python functions (their `paths` dict, read by the
# table in the binding) and the CLI's assign, evaluate and rank (the table's flags): each key is
# named in the docstrings, each table default is accepted as typed, an unknown key is refused.
path_defaults = table_defaults("telescope-paths")
if not path_defaults:
    failures.append("`pupilxt schema --table telescope-paths` gives no defaults")
tiny = pupilxt.evaluate("0,2,6", sampling=pupilxt.Sampling(pupil_px=16, realisations=8, bins=4))
for function in (pupilxt.assign, pupilxt.calibrate, pupilxt.rank, pupilxt.LayoutEvaluation.write_oifits):
    for key in path_defaults:
        if key not in (function.__doc__ or ""):
            failures.append(f"pupilxt.{function.__name__}: its docstring does not name the paths key {key}")
paths_checked = 0
helps = {command: run(command, "--help").stdout for command in ("assign", "evaluate", "rank")}
for key, text in path_defaults.items():
    value = text.strip('"') if key == "delta_model" else (int(text) if key == "delta_snapshots" else float(text))
    paths = {"delta_model": "per_position", key: value}
    try:
        pupilxt.calibrate(tiny, "chara", {"model": "ud:1", "declination_deg": 30, "hour_angles": 1}, telescopes="S1,E1,W1",
                          paths=paths)
        paths_checked += 1
    except (ValueError, TypeError) as e:
        failures.append(f"calibrate(paths={paths!r}): the table's default refused: {e}")
    flag = "--" + key.replace("_", "-")
    for command, text in helps.items():
        if flag not in text:
            failures.append(f"pupilxt {command} --help: no {flag} (the telescope-path key {key})")
try:
    pupilxt.calibrate(tiny, "chara", {"model": "ud:1", "declination_deg": 30}, telescopes="S1,E1,W1", paths={"sideways": 1})
    failures.append("calibrate(paths={'sideways': 1}) accepted an unknown key")
except ValueError as e:
    if "paths.sideways" not in str(e):
        failures.append(f"calibrate(paths={{'sideways': 1}}): the error does not name paths.sideways: {e}")
print(f"7. {paths_checked} telescope-path keys checked in the Python functions and the CLI's flags")

for f in failures:
    print("FAIL", f)
print("ok" if not failures else f"{len(failures)} failures")
sys.exit(1 if failures else 0)
