"""Docstrings stay on the public Python API (issue #20 item 3): numpydoc sections with every
parameter documented on every public function, a docstring on every public class and on each of its
public attributes, properties and methods, units where a name's suffix says one.

Run with PYTHONPATH=<build>/python (the built package). When Debian's python3-numpydoc is
installed, numpydoc.validate also checks every function (errors GL08, PR01, PR02, RT01 only).

Docstrings of the classes bound in C++ (python/src/*.cpp) that are still missing are listed in
MISSING_CPP_DOCSTRINGS: their checks are strict xfails, so a NEW missing docstring fails the test
and a docstring added in C++ (an XPASS) fails it too until its name is taken off the list.
"""
import doctest
import inspect
import re

import pytest

import pupilxt

CLASSES = ["Layout", "Condition", "Sampling", "SearchResult", "CheckResult", "SimulationResult",
           "LayoutEvaluation", "RankResult", "RankedLayout", "CandidateSummary", "AssignResult",
           "BaselineCrosstalk", "TermLeak", "BandError", "ChannelError"]

# Functions attached to the C++ classes by python/pupilxt/__init__.py: numpydoc like the functions.
ATTACHED = ["LayoutEvaluation.to_pandas", "LayoutEvaluation.to_xarray", "LayoutEvaluation.write_oifits",
            "AssignResult.write_oifits", "AssignResult.closure_phases", "Condition.from_json",
            "Sampling.from_json", "Layout.from_json"]

# The unit a name's suffix promises, and words that state it in a docstring.
UNITS = {
    "_m": ("metre", "meter", " m ", " m,", " m)", "(m)"),
    "_um": ("micrometre", "micrometer", "micron", " um"),
    "_mas": ("mas", "milliarcsecond"),
    "_deg": ("degree",),
    "_h": ("hour",),
    "_arcsec": ("arcsec",),
    "_gib": ("gib",),
    "_seconds": ("second", ", s", " s)", "wall time"),
}

# Bound in C++ without a docstring of their own (a pybind11 method's generated signature line does
# not count): to be added in python/src/*.cpp. "Class" alone: the class docstring; "Class.attr |
# unit": the attribute's docstring states no unit.
MISSING_CPP_DOCSTRINGS: set = set()  # every C++ member has its docstring now; keep it so

SECTION = re.compile(r"^(\S[^\n]*)\n-{3,}\s*$", re.M)


def public_functions():
    return [name for name in pupilxt.__all__ if inspect.isfunction(getattr(pupilxt, name))]


def resolve(dotted):
    owner, _, name = dotted.rpartition(".")
    return getattr(getattr(pupilxt, owner), name) if owner else getattr(pupilxt, name)


def sections(doc):
    """{section title: its text} of a numpydoc docstring; "" holds the summaries."""
    doc = inspect.cleandoc(doc or "")
    found = {"": doc}
    marks = list(SECTION.finditer(doc))
    if marks:
        found[""] = doc[:marks[0].start()]
    for i, mark in enumerate(marks):
        end = marks[i + 1].start() if i + 1 < len(marks) else len(doc)
        found[mark.group(1).strip()] = doc[mark.end():end]
    return found


def documented_parameters(text):
    """{parameter name: its description} of a Parameters section ("a, b : int" names two)."""
    entries, current = {}, []
    for line in text.splitlines():
        if line and not line[0].isspace():
            names = line.split(" : ")[0]
            current = [n.strip() for n in names.split(",") if n.strip()]
            for n in current:
                entries[n] = ""
        else:
            for n in current:
                entries[n] += line.strip() + " "
    return entries


def signature_parameters(function):
    """The parameters to document: all but self/cls; **kwargs as '**name' (documented or not)."""
    parameters = list(inspect.signature(function).parameters.values())
    if parameters and parameters[0].name in ("self", "cls"):
        parameters = parameters[1:]
    return [p for p in parameters if p.kind is not inspect.Parameter.VAR_KEYWORD]


def unit_of(name):
    for suffix in sorted(UNITS, key=len, reverse=True):
        if name.endswith(suffix):
            return suffix
    return None


def states_unit(text, suffix):
    text = " " + " ".join(text.lower().split()) + " "
    return any(word in text for word in UNITS[suffix])


def prose(doc, name):
    """A docstring without the signature lines pybind11 generates ("name(self: ...) -> ...")."""
    lines = [line for line in (doc or "").splitlines()
             if not re.match(rf"\s*({re.escape(name)}|\d+\. {re.escape(name)})\(.*\)( -> .*)?\s*$", line)
             and line.strip() != "Overloaded function."]
    return "\n".join(lines).strip()


def known(key):
    """A strict xfail for a check listed in MISSING_CPP_DOCSTRINGS, nothing otherwise."""
    if key in MISSING_CPP_DOCSTRINGS:
        return [pytest.mark.xfail(strict=True,
                                  reason=f"{key}: no docstring in C++ yet (MISSING_CPP_DOCSTRINGS)")]
    return []


def attribute_doc(cls, name):
    raw = inspect.getattr_static(cls, name)
    if isinstance(raw, (staticmethod, classmethod)):
        raw = raw.__func__
    doc = getattr(raw, "__doc__", None)
    if isinstance(raw, property) or type(raw).__name__ == "property":
        return doc or ""
    return prose(doc, name)


def class_members():
    for class_name in CLASSES:
        cls = getattr(pupilxt, class_name)
        for name in sorted(dir(cls)):
            if name.startswith("_"):
                continue
            raw = inspect.getattr_static(cls, name)
            if inspect.isclass(raw):  # nested enums and the like: their own docstring
                continue
            yield class_name, name


MEMBERS = list(class_members())


# Functions -------------------------------------------------------------------------------------

FUNCTIONS = public_functions() + ATTACHED


def test_all_lists_the_public_functions_and_input_classes():
    for name in ("search", "check", "layout", "catalogue", "simulate", "evaluate", "rank", "assign",
                 "calibrate", "conditions_from_physical", "physical_to_dimensionless",
                 "Layout", "Condition", "Sampling"):
        assert name in pupilxt.__all__, name
    for name in pupilxt.__all__:
        assert hasattr(pupilxt, name), name


def test_module_docstring_states_units():
    doc = pupilxt.__doc__ or ""
    for phrase in ("beam diameters", "lambda/d", "telescope diameter", "milliarcseconds", "metres",
                   "hours", "degrees", "micrometres", "ValueError", "KeyboardInterrupt"):
        assert phrase in doc, phrase


@pytest.mark.parametrize("dotted", FUNCTIONS)
def test_function_has_numpydoc_sections(dotted):
    function = resolve(dotted)
    doc = inspect.getdoc(function)
    assert doc and doc.strip(), f"{dotted}: no docstring"
    found = sections(doc)
    summary = found[""].strip().split("\n\n")
    assert summary[0] and "\n" not in summary[0], f"{dotted}: the summary is not one line"
    assert len(summary) >= 2, f"{dotted}: no extended summary"
    assert "Returns" in found and found["Returns"].strip(), f"{dotted}: no Returns section"
    if signature_parameters(function) or any(
            p.kind is inspect.Parameter.VAR_KEYWORD for p in inspect.signature(function).parameters.values()):
        assert "Parameters" in found, f"{dotted}: no Parameters section"


@pytest.mark.parametrize("dotted", FUNCTIONS)
def test_every_parameter_documented_with_units(dotted):
    function = resolve(dotted)
    documented = documented_parameters(sections(inspect.getdoc(function)).get("Parameters", ""))
    for parameter in signature_parameters(function):
        assert parameter.name in documented, f"{dotted}: parameter {parameter.name} not documented"
        assert documented[parameter.name].strip(), f"{dotted}: parameter {parameter.name} has no description"
        suffix = unit_of(parameter.name)
        if suffix:
            assert states_unit(documented[parameter.name], suffix), \
                f"{dotted}: parameter {parameter.name} does not state its unit ({suffix})"
    names = {p.name for p in signature_parameters(function)} | {
        "**" + p.name for p in inspect.signature(function).parameters.values()
        if p.kind is inspect.Parameter.VAR_KEYWORD}
    unknown = set(documented) - names
    assert not unknown, f"{dotted}: documents parameters it does not have: {sorted(unknown)}"


@pytest.mark.parametrize("dotted", FUNCTIONS)
def test_raises_section_names_the_errors(dotted):
    found = sections(inspect.getdoc(resolve(dotted)))
    assert "Raises" in found, f"{dotted}: no Raises section"
    raises = found["Raises"]
    if dotted in ("simulate", "evaluate", "rank", "assign"):
        for error in ("ValueError", "TypeError", "MemoryError", "KeyboardInterrupt"):
            assert error in raises, f"{dotted}: Raises does not name {error}"
    if dotted in public_functions() and dotted != "catalogue":
        assert "ValueError" in raises and "TypeError" in raises, dotted


@pytest.mark.parametrize("dotted", ["simulate", "evaluate", "rank", "assign"])
def test_comm_behaviour_stated(dotted):
    doc = inspect.getdoc(resolve(dotted))
    assert "rank 0" in doc and "None" in doc and "MPI.COMM_WORLD" in doc, dotted


def test_examples_run():
    """The doctest examples not marked +SKIP give what they say (all of them are cheap)."""
    finder, runner = doctest.DocTestFinder(), doctest.DocTestRunner(optionflags=doctest.ELLIPSIS)
    tried = 0
    for dotted in FUNCTIONS:
        for test in finder.find(resolve(dotted), dotted, globs={"pupilxt": pupilxt}):
            result = runner.run(test, out=lambda text: None)
            tried += result.attempted
            assert result.failed == 0, f"{dotted}: {result.failed} example(s) failed"
    assert tried > 0


# Classes ---------------------------------------------------------------------------------------

@pytest.mark.parametrize("class_name", [pytest.param(c, marks=known(c)) for c in CLASSES])
def test_class_has_docstring(class_name):
    cls = getattr(pupilxt, class_name)
    assert class_name in dir(pupilxt), class_name
    assert prose(cls.__doc__, class_name), f"{class_name}: no class docstring"


@pytest.mark.parametrize("class_name,name", [
    pytest.param(c, n, marks=known(f"{c}.{n}"), id=f"{c}.{n}") for c, n in MEMBERS])
def test_class_member_has_docstring(class_name, name):
    doc = attribute_doc(getattr(pupilxt, class_name), name)
    assert doc.strip(), f"{class_name}.{name}: no docstring"


@pytest.mark.parametrize("class_name,name", [
    pytest.param(c, n, marks=known(f"{c}.{n} | unit"), id=f"{c}.{n}") for c, n in MEMBERS if unit_of(n)])
def test_class_member_states_unit(class_name, name):
    doc = attribute_doc(getattr(pupilxt, class_name), name)
    assert states_unit(doc, unit_of(name)), f"{class_name}.{name}: its docstring does not state the unit"


def test_missing_list_names_real_members():
    """Every entry of MISSING_CPP_DOCSTRINGS is a class or member that exists (no stale names)."""
    members = {f"{c}.{n}" for c, n in MEMBERS}
    for key in MISSING_CPP_DOCSTRINGS:
        target = key.split(" | ")[0]
        assert target in CLASSES or target in members, key


# numpydoc (when Debian's python3-numpydoc is installed) -----------------------------------------

NUMPYDOC_ERRORS = {"GL08", "PR01", "PR02", "RT01"}


@pytest.mark.parametrize("dotted", FUNCTIONS)
def test_numpydoc_validate(dotted):
    validate = pytest.importorskip("numpydoc.validate", reason="python3-numpydoc not installed")
    report = validate.validate(f"pupilxt.{dotted}")
    errors = [(code, message) for code, message in report["errors"] if code in NUMPYDOC_ERRORS]
    assert not errors, f"pupilxt.{dotted}: {errors}"
