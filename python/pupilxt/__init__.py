"""pupilxt: a design aid for image-plane beam combiners of optical interferometers.

The Python face of the pupilxt C++ library (the same code as the ``pupilxt`` command line, so the
same numbers for the same seed and sizes).

Units
-----
Units throughout:

* beam positions, separations, lengths and spatial frequencies: beam diameters ``d``;
* the pinhole radius: ``lambda/d``;
* ``alpha = D / r0`` with ``D`` the telescope diameter; ``delta = 4 lambda z / (pi d^2)``;
* the stop diameter ``beta``: beam diameters (``float('inf')`` or ``"inf"``: no stop).

On the sky (:func:`assign`, :func:`calibrate`): V^2 dimensionless, diameters and separations in
milliarcseconds (mas), baselines and station positions in metres, hour angles in hours,
declinations in degrees, wavelengths in micrometres. A name's suffix gives its unit: ``_m``
metres, ``_um`` micrometres, ``_mas`` milliarcseconds, ``_deg`` degrees, ``_h`` hours.

Functions
---------
:func:`search`, :func:`check`, :func:`layout`, :func:`catalogue`, :func:`simulate`,
:func:`evaluate`, :func:`rank`, :func:`assign`, :func:`calibrate`, :func:`conditions_from_physical`,
:func:`physical_to_dimensionless`.

Classes
-------
:class:`Layout`, :class:`Condition`, :class:`Sampling` (inputs); the results
:class:`SearchResult`, :class:`CheckResult`, :class:`SimulationResult`,
:class:`LayoutEvaluation` (with :class:`BaselineCrosstalk`, :class:`TermLeak`),
:class:`RankResult` (with :class:`RankedLayout`, :class:`CandidateSummary`) and
:class:`AssignResult`.

Errors
------
Bad values raise ``ValueError`` with the command line's one-line message (naming the parameter and
the accepted range), wrong types ``TypeError``; an output that cannot be written ``OSError``, a run
beyond the memory limit ``MemoryError``. Long calls (simulate, evaluate, rank, assign) release the
GIL, use every core by default (``Sampling(threads=0)``) and stop on Ctrl-C with
``KeyboardInterrupt``.

Results
-------
The results compare by value: ``a == b`` when their ``to_json()`` documents are equal, wall
times, thread and process counts and cache bookkeeping aside; they pickle and ``copy.deepcopy``.
They are not hashable (``hash(result)`` raises ``TypeError``), as numpy arrays are not; the
inputs :class:`Layout`, :class:`Condition` and :class:`Sampling` are.

MPI
---
:func:`simulate`, :func:`evaluate`, :func:`rank` and :func:`assign` take ``comm=``, an mpi4py
communicator (``MPI.COMM_WORLD``): every rank computes its share, only rank 0 returns the result,
the other ranks get ``None``.
"""
import os as _os
import warnings as _warnings

# The catalogue ships inside the package; the library looks for it through PUPILXT_LAYOUTS
# (its own executable-relative lookup would search beside the Python interpreter).
_HERE = _os.path.dirname(_os.path.abspath(__file__))
_LAYOUTS = _os.path.join(_HERE, "layouts")
if not _os.environ.get("PUPILXT_LAYOUTS") and _os.path.isdir(_LAYOUTS):
    _os.environ["PUPILXT_LAYOUTS"] = _LAYOUTS
# The arrays/ catalogue (assign, calibrate) likewise, through PUPILXT_ARRAYS: the package's own copy,
# else the share/pupilxt/arrays of the tree it sits in (<build>/python/pupilxt in a build tree,
# <prefix>/lib/python3.X/dist-packages/pupilxt installed).
for _arrays in (_os.path.join(_HERE, "arrays"), _os.path.join(_HERE, "..", "..", "share", "pupilxt", "arrays"),
                _os.path.join(_HERE, "..", "..", "..", "..", "share", "pupilxt", "arrays")):
    if not _os.environ.get("PUPILXT_ARRAYS") and _os.path.isdir(_arrays):
        _os.environ["PUPILXT_ARRAYS"] = _os.path.normpath(_arrays)

from . import _pupilxt  # noqa: E402
from ._pupilxt import (  # noqa: E402,F401
    AssignResult,
    BandError,
    BaselineCrosstalk,
    CandidateSummary,
    ChannelError,
    CheckResult,
    Condition,
    Detector,
    Layout,
    LayoutEvaluation,
    RankedLayout,
    RankResult,
    Sampling,
    SearchResult,
    SimulationResult,
    TermLeak,
    TotalError,
)
from ._progress import is_bool as _is_bool, progress_reporter as _progress_reporter  # noqa: E402

__version__ = _pupilxt.__version__
__all__ = [
    "search", "check", "layout", "catalogue", "simulate", "evaluate", "rank", "assign", "calibrate",
    "conditions_from_physical", "physical_to_dimensionless", "total_error",
    "band_error", "object_band_error",
    "Layout", "Condition", "Sampling", "Detector",
]


def _optional_module(name, needed_by):
    """The optional module `name` (pandas, xarray: not dependencies of pupilxt), or an ImportError
    saying which call needs it and the Debian package that provides it."""
    import importlib
    try:
        return importlib.import_module(name)
    except ImportError as error:
        raise ImportError("%s needs %s (apt-get install python3-%s)" % (needed_by, name, name)) from error


def _decimal(value, field, grid="0.01"):
    # Exact decimal text; a computed real within 1e-9 of a multiple of `grid` is that multiple.
    return None if value is None else _pupilxt._decimal(value, field, grid)


def _integer(value, field):
    # An int from an int, a numpy integer or a dimensionless integral Quantity; TypeError otherwise.
    if value is None or isinstance(value, int):
        return value
    text = _pupilxt._decimal(value, field, "1")
    if isinstance(value, (bool, str)) or "." in text:
        raise TypeError(f"{field}: expected an integer, got {type(value).__name__} {value!r}")
    return int(text)


def _flag(value, field):
    # A bool from a bool or a numpy bool; TypeError otherwise: a Quantity's truth value is
    # ambiguous (astropy warns) and a string's is always True, so neither is a yes or a no.
    if _is_bool(value):
        return bool(value)
    raise TypeError(f"{field}: expected True or False, got {type(value).__name__} {value!r}")


def _real(value, field):
    # A float from any real number type (numpy, dimensionless Quantity); TypeError otherwise.
    value = _pupilxt._plain(value, field)
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise TypeError(f"{field}: expected a number, got {type(value).__name__} {value!r}")
    return float(value)


def _search_limits(beams, grid, min_spacing, min_baseline, gap, max_length, slack):
    # The limits as the exact decimal text the library parses, named in errors by their keywords (the keys).
    step = _decimal(grid, "grid")
    return (_integer(beams, "beams"), step, _decimal(min_spacing, "min_spacing", step),
            _decimal(min_baseline, "min_baseline", step), _decimal(gap, "gap", step),
            _decimal(max_length, "max_length", step), _decimal(slack, "slack", step))


def _as_layout(value, field="layout"):
    if isinstance(value, Layout):
        return value
    if isinstance(value, (str, _os.PathLike)):
        return layout(_os.fspath(value))
    return Layout(value)


def _envelope(conditions):
    # A Condition or a list of them; None: the MROI worst case.
    if conditions is None:
        return [Condition.mroi_worst_case()]
    return [conditions] if isinstance(conditions, Condition) else list(conditions)


def search(beams, *, grid=1, min_spacing=None, min_baseline=None, gap=None, max_length=None,
           slack=None, limit=None, threads=0):
    """Find every shortest (or near-shortest) non-redundant layout of `beams` beams.

    The search of ``pupilxt search``. All lengths are in beam diameters ``d`` and must be whole
    multiples of `grid` (numbers or exact decimal strings such as ``"0.5"``; a computed real within
    1e-9 of a grid multiple is taken as that multiple). Without `max_length` and `slack` only the
    layouts of the proven optimal length are listed. The GIL is released while it runs.

    Parameters
    ----------
    beams : int
        Number of beams, 2 to 24.
    grid : float or str, default 1
        Beam positions are multiples of this many beam diameters ``d``.
    min_spacing : float or str, optional
        Adjacent beams at least this far apart, in beam diameters ``d`` (a stop of diameter beta
        needs ``min_spacing >= beta``). Default None: one grid step.
    min_baseline : float or str, optional
        Shortest baseline, in beam diameters ``d`` (clears the DC term). Default None: one grid step.
    gap : float or str, optional
        Any two MTF terms, the DC term at 0 included, at least this far apart, in beam diameters
        ``d``. Default None: one grid step.
    max_length : float or str, optional
        List every layout up to this length, in beam diameters ``d``. Default None.
    slack : float or str, optional
        Or list every layout up to the optimal length + `slack`, in beam diameters ``d``. Default
        None. Neither `max_length` nor `slack`: the proven optimal length only.
    limit : int, optional
        At most this many layouts, shortest first. Default None: no limit.
    threads : int, default 0
        Threads; 0 = all cores. The result does not depend on it.

    Returns
    -------
    SearchResult
        ``.optimal_length`` (beam diameters), ``.proven``, ``.layouts`` (:class:`Layout`, one per
        mirror pair) and ``.to_json()`` (the document ``pupilxt search --json`` writes).

    Raises
    ------
    ValueError
        A bad value, e.g. `beams` outside 2..24 or a length that is not a multiple of `grid`: the
        the library's one-line message, naming the parameter by its keyword (``beams``, ``grid``,
        ``min_spacing``, ...) and the accepted range.
    TypeError
        A wrong type, e.g. a non-integral `beams`, `limit` or `threads`.

    See Also
    --------
    check : Check one proposed layout against the same limits.
    rank : Rank the layouts found by their crosstalk.

    Examples
    --------
    >>> import pupilxt
    >>> result = pupilxt.search(4)
    >>> result.optimal_length, result.proven
    (6.0, True)
    >>> [found.positions.tolist() for found in result.layouts]
    [[0.0, 1.0, 4.0, 6.0]]
    """
    return _pupilxt._search(*_search_limits(beams, grid, min_spacing, min_baseline, gap, max_length, slack),
                            _integer(limit, "limit"), _integer(threads, "threads"))


def check(layout, *, grid=1, min_spacing=None, min_baseline=None, gap=None, optimum="auto", threads=0):
    """Check a proposed layout: non-redundancy, spacing, baseline and MTF-gap limits, optimum.

    The check of ``pupilxt check``. The limits are in beam diameters ``d``, multiples of `grid`;
    ``None`` means one grid step. With ``optimum="auto"`` the optimal length is searched when that
    search is estimated under 10 s.

    Parameters
    ----------
    layout : Layout, str, path-like or sequence of float
        A :class:`Layout`, a comma list ``"0,2,6"``, a JSON file, a catalogue name or a sequence of
        positions (positions in beam diameters ``d``).
    grid : float or str, default 1
        Grid of the positions and limits, in beam diameters ``d``.
    min_spacing : float or str, optional
        Smallest spacing of adjacent beams allowed, in beam diameters ``d``. Default None: one grid
        step.
    min_baseline : float or str, optional
        Shortest baseline allowed, in beam diameters ``d``. Default None: one grid step.
    gap : float or str, optional
        Smallest distance allowed between two MTF terms (the DC term at 0 included), in beam
        diameters ``d``. Default None: one grid step.
    optimum : {"auto", "always", "never"}, default "auto"
        Whether to search the optimal length: ``"auto"`` when the search is estimated under 10 s,
        ``"always"`` or ``"never"``.
    threads : int, default 0
        Threads for the optimum search; 0 = all cores.

    Returns
    -------
    CheckResult
        ``.satisfied``, ``.violations`` (one line per broken limit), ``.optimal_length`` (beam
        diameters or None) and ``.to_json()`` (the document ``pupilxt check --json`` writes).

    Raises
    ------
    ValueError
        A bad value (an unreadable layout, a position off the grid, an unknown `optimum`): the
        one-line message naming the parameter (``layout``, ``grid``, ``optimum``, ...) and the
        accepted range.
    TypeError
        A wrong type, e.g. a non-integral `threads`.

    See Also
    --------
    search : Every layout that satisfies the limits.

    Examples
    --------
    >>> import pupilxt
    >>> result = pupilxt.check("0,1,4,6")
    >>> result.satisfied, result.optimal_length
    (True, 6.0)
    >>> pupilxt.check([0, 1, 2]).violations
    ['baseline 1 is repeated: beams 0-1 and beams 1-2']
    """
    given = layout if isinstance(layout, Layout) else None
    step = _decimal(grid, "grid")
    argument = "" if given is not None else (
        _os.fspath(layout) if isinstance(layout, (str, _os.PathLike))
        else ",".join(_pupilxt._decimal(x, "layout", step) for x in layout))
    return _pupilxt._check(argument, given, step, _decimal(min_spacing, "min_spacing", step),
                           _decimal(min_baseline, "min_baseline", step), _decimal(gap, "gap", step),
                           optimum, _integer(threads, "threads"))


def layout(argument, *, grid=None):
    """A layout from a catalogue name, a comma list or a JSON file, as ``--layout`` reads it.

    `argument` is a catalogue name (``"mroi-fourier"``), a comma list in beam diameters
    (``"0,2,6"``) or a JSON file with ``positions``. A catalogue layout carries its key as ``.name``
    (an empty string otherwise).

    Parameters
    ----------
    argument : str or path-like
        Catalogue name, comma list of positions in beam diameters ``d``, or JSON file.
    grid : float or str, optional
        Grid of the positions, in beam diameters ``d``. Default None: the coarsest grid (1, 0.5,
        0.25, 0.1, 0.05, 0.01 beam diameters) that holds the positions.

    Returns
    -------
    Layout
        The layout (positions in beam diameters ``d``), named after its catalogue key if it has one.

    Raises
    ------
    ValueError
        `argument` is neither a comma list, a JSON file nor a catalogue name, or its positions are
        invalid (the message names ``--layout`` and what is accepted).
    TypeError
        `argument` is not a string or a path.

    See Also
    --------
    catalogue : Every catalogue entry.

    Examples
    --------
    >>> import pupilxt
    >>> pupilxt.layout("0,2,6")
    pupilxt.Layout([0, 2, 6], grid=1)
    >>> pupilxt.layout("mroi-fourier").name
    'mroi-fourier'
    """
    argument = _os.fspath(argument)
    result = _pupilxt._resolve_layout(argument, grid, "layout")
    result.name = _pupilxt._catalogue_key(argument)
    return result


def catalogue():
    """The ``layouts/`` catalogue as a list of dicts.

    One dict per entry of the folder ``$PUPILXT_LAYOUTS`` (set to the package's copy when unset at
    import). Each entry's layout carries its key as ``.name``.

    Returns
    -------
    list of dict
        Per entry: ``key``, ``name``, ``instrument``, ``reference``, ``units``, ``file`` and
        ``layout`` (a :class:`Layout`, positions in beam diameters or the entry's units).

    Raises
    ------
    ValueError
        A catalogue file that cannot be read (the library's one-line message).

    See Also
    --------
    layout : One layout by its catalogue key.

    Examples
    --------
    >>> import pupilxt
    >>> entries = pupilxt.catalogue()
    >>> sorted(entries[0])
    ['file', 'instrument', 'key', 'layout', 'name', 'reference', 'units']
    >>> "mroi-fourier" in [entry["key"] for entry in entries]
    True
    """
    entries = _pupilxt._catalogue(_os.environ.get("PUPILXT_LAYOUTS", _LAYOUTS))
    for entry in entries:
        entry["layout"].name = entry["key"]
    return entries


def conditions_from_physical(*, telescope_diameter_m=1.4, seeing_fwhm_arcsec=1.0, r0_at_500nm_m=0.0,
                             seeing_factor=0.98, wavelength_um=2.2, zenith_angle_deg=0.0, legs=None,
                             **condition):
    """A :class:`Condition` from physical units (the library's ``to_dimensionless``).

    alpha = D / r0 (r0 scaled to the wavelength and zenith angle), per-beam delta summed over the
    legs, gamma = largest / smallest delta. See :func:`physical_to_dimensionless` for the
    intermediate figures.

    Parameters
    ----------
    telescope_diameter_m : float, default 1.4
        D, the telescope diameter, metres.
    seeing_fwhm_arcsec : float, default 1.0
        Seeing FWHM at 0.5 um at zenith, arcseconds (used unless `r0_at_500nm_m` > 0).
    r0_at_500nm_m : float, default 0.0
        Fried parameter r0 at 500 nm at zenith, metres; a value > 0 wins over the seeing.
    seeing_factor : float, default 0.98
        FWHM = factor * lambda / r0 (the paper's MROI numbers use 1.0).
    wavelength_um : float, default 2.2
        Observing wavelength, micrometres.
    zenith_angle_deg : float, default 0.0
        Zenith angle, degrees.
    legs : list of dict
        Required: a list of ``{"beam_diameter_m": d, "length_per_beam_m": [z per beam]}`` (beam
        diameter d and propagation length z per beam, metres), the uncompressed leg first.
    **condition
        Other :class:`Condition` fields (``beta``, ``pinhole``, ...).

    Returns
    -------
    Condition
        The condition in dimensionless units (alpha, deltas, gamma) with the other fields given.

    Raises
    ------
    ValueError
        A bad value, `legs` missing or empty, or an unknown Condition field: the message names the
        key (e.g. ``legs``, ``physical.telescope_diameter_m``) and the accepted range.
    TypeError
        A wrong type (a string where a number is expected, a Quantity of the wrong unit).

    See Also
    --------
    physical_to_dimensionless : The intermediate figures (r0, deltas per leg).

    Examples
    --------
    >>> import pupilxt
    >>> condition = pupilxt.conditions_from_physical(
    ...     legs=[{"beam_diameter_m": 0.0127, "length_per_beam_m": [1.0, 2.0, 3.0]}])
    >>> round(condition.alpha, 3), condition.gamma
    (2.341, 3.0)
    """
    physical = dict(telescope_diameter_m=telescope_diameter_m, seeing_fwhm_arcsec=seeing_fwhm_arcsec,
                    r0_at_500nm_m=r0_at_500nm_m, seeing_factor=seeing_factor,
                    wavelength_um=wavelength_um, zenith_angle_deg=zenith_angle_deg,
                    legs=list(legs) if legs is not None else [])
    return Condition(physical=physical, **condition)


def physical_to_dimensionless(**physical):
    """The ``pupilxt conditions --json`` document for physical conditions.

    The conditions are given as the keywords of :func:`conditions_from_physical`; the document holds
    r0, alpha, the deltas per beam and leg and gamma.

    Parameters
    ----------
    **physical
        The physical keywords of :func:`conditions_from_physical`: ``telescope_diameter_m``
        (metres), ``seeing_fwhm_arcsec`` (arcseconds), ``r0_at_500nm_m`` (metres),
        ``seeing_factor``, ``wavelength_um`` (micrometres), ``zenith_angle_deg`` (degrees) and
        ``legs`` (required; beam diameters and lengths in metres). Left out: the same defaults.

    Returns
    -------
    dict
        The document: ``query`` (the physical input), ``dimensionless`` (``r0_m`` in metres,
        ``alpha``, ``deltas`` per beam, ``delta_per_leg``, ``largest_delta``, ``smallest_delta``,
        ``gamma``), ``program`` and ``schema_version``.

    Raises
    ------
    ValueError
        A bad value, an unknown key or empty `legs`: the message names the key (e.g.
        ``physical.foo``, ``legs``) and the accepted range.
    TypeError
        A wrong type.

    See Also
    --------
    conditions_from_physical : The same as a :class:`Condition`.

    Examples
    --------
    >>> import pupilxt
    >>> document = pupilxt.physical_to_dimensionless(
    ...     legs=[{"beam_diameter_m": 0.0127, "length_per_beam_m": [1.0, 2.0, 3.0]}])
    >>> document["dimensionless"]["gamma"]
    3.0
    """
    return _pupilxt._conditions_document(physical)


def _processes(comm):
    # An mpi4py communicator as its Fortran handle; None: this process alone, which under an MPI
    # launcher means every rank runs the whole job (said once).
    if comm is None:
        if _pupilxt._started_by_launcher() and not _WARNED_ALONE:
            _WARNED_ALONE.append(True)
            _warnings.warn("pupilxt: started by an MPI launcher without comm=: each rank runs the whole job alone "
                           "(pass comm=MPI.COMM_WORLD to share it)", RuntimeWarning, stacklevel=3)
        return None
    if not hasattr(comm, "py2f") or not hasattr(comm, "Get_rank"):
        raise TypeError(f"comm: expected an mpi4py communicator (MPI.COMM_WORLD), got {type(comm).__name__}")
    return comm.py2f()


_WARNED_ALONE = []


def _on_root(result, comm):
    # With a communicator every rank computes, the root alone returns the result; the others None.
    return result if comm is None or comm.Get_rank() == 0 else None


def _run_with_progress(progress, call):
    reporter = _progress_reporter(progress)
    try:
        return call(reporter)
    finally:
        if reporter is not None:
            reporter.close()


def simulate(condition=None, sampling=None, *, separation=0.0, progress=False, comm=None):
    """The two-beam crosstalk simulation (the paper's pipeline), as ``pupilxt simulate``.

    Two beams through the atmosphere, the stop and the propagation; the V^2 curves over spatial
    frequency. The GIL is released while it runs; it uses every core by default
    (``Sampling(threads=0)``).

    Parameters
    ----------
    condition : Condition, optional
        Default ``Condition.paper_two_beam()`` (alpha 9, beta 2, delta 0.5, gamma 1, T 0).
    sampling : Sampling, optional
        Default ``Sampling()`` (120 px pupil, 10,000 realisations in 20 bins, seed 1, all cores).
    separation : float, default 0.0
        Beam 2's position in beam diameters ``d`` (0: the paper's 4, or beta when beta > 4).
    progress : bool or callable, default False
        True shows a tqdm bar (or a plain stderr line without tqdm); a callable
        ``progress(what, done, total)`` is called instead.
    comm : mpi4py communicator, optional
        An mpi4py communicator (``MPI.COMM_WORLD``) sharing the run over
        ``mpirun -np K python3 ...``: the numbers of ``mpirun -np K pupilxt``, bit for bit; only rank 0
        returns the result, the other ranks get ``None``. Default None: this process alone (under an
        MPI launcher each rank runs the whole job, said once by a ``RuntimeWarning``).

    Returns
    -------
    SimulationResult or None
        ``.spatial_frequency`` (beam diameters), ``.v2``, ``.v2_stderr`` and ``.v2_bins`` (numpy
        arrays), ``.to_json()`` (the ``--json`` document). ``None`` on the ranks other than 0 when
        `comm` is given.

    Raises
    ------
    ValueError
        A bad value: the command line's one-line message, naming the parameter (or the Condition /
        Sampling field) and the accepted range.
    TypeError
        A wrong type, e.g. `comm` not an mpi4py communicator.
    MemoryError
        The run would exceed the memory limit (``Sampling.memory_limit_gib``).
    KeyboardInterrupt
        Ctrl-C: it stops within about a second.

    See Also
    --------
    evaluate : The full n-beam simulation of a layout.

    Examples
    --------
    >>> import pupilxt
    >>> result = pupilxt.simulate(sampling=pupilxt.Sampling(pupil_px=16, realisations=8, bins=4))
    >>> result.v2.shape == result.spatial_frequency.shape
    True
    """
    condition = Condition.paper_two_beam() if condition is None else condition
    sampling = Sampling() if sampling is None else sampling
    handle = _processes(comm)
    return _on_root(_run_with_progress(progress, lambda reporter: _pupilxt._simulate(
        condition, sampling, _real(separation, "separation"), reporter, handle)), comm)


def evaluate(layout, conditions=None, sampling=None, *, curves=True, progress=False, checkpoint=None, comm=None,
             closure_terms=False, pixel_detector=None):
    """Crosstalk of a whole layout: the full n-beam simulation, as ``pupilxt evaluate``.

    Every baseline's V^2 with all beams present against its own term alone, worst case over the
    conditions (the envelope). The GIL is released while it runs; it uses every core by default
    (``Sampling(threads=0)``).

    Parameters
    ----------
    layout : Layout, str, path-like or sequence of float
        A :class:`Layout`, a catalogue name, a comma list or a JSON file (positions in beam
        diameters ``d``).
    conditions : Condition or list of Condition, optional
        The envelope: worst case over them. Default ``[Condition.mroi_worst_case()]``.
    sampling : Sampling, optional
        Default ``Sampling()``.
    curves : bool, default True
        Also the measured V^2 over all spatial frequencies (``.curves``).
    progress : bool or callable, default False
        As in :func:`simulate`.
    checkpoint : str or path-like, optional
        A path; finished bins are saved there (per condition ``.c<i>``) and resumed. Default None:
        no checkpoint.
    comm : mpi4py communicator, optional
        As in :func:`simulate`: an mpi4py communicator (``MPI.COMM_WORLD``) sharing the realisations; only
        rank 0 returns the result, the other ranks get ``None``.
    closure_terms : bool, default False
        Also split each triangle's triple product by the object's factors, so that
        :func:`calibrate` gives the calibrated closure phases on a resolved target (as
        ``pupilxt evaluate --array --target``); a point source only.
    pixel_detector : Detector or dict, optional
        The pixel detector (``pupilxt evaluate --magnitude M --pixel-detector``, docs/detector.md):
        each realisation's image binned onto this detector's pixels as one frame, its photon and
        read noise drawn per pixel from the realisation's seeded stream; the Monte-Carlo figures
        reach :func:`total_error` of the result (``.to_json()["baselines"][b]["monte_carlo"]``,
        ``"monte_carlo_triangles"``). A dict is ``Detector(**pixel_detector)``. Default None: off
        (every figure as without it).

    Returns
    -------
    LayoutEvaluation or None
        Per-baseline numpy arrays ``.spatial_frequency`` (beam diameters), ``.v2_own``,
        ``.v2_measured``, ``.delta_v2``, ``.delta_v2_stderr``, ``.dc``, the leak breakdown in
        ``.baselines``, ``.worst``, ``.to_json()``, ``.to_pandas()`` (when pandas is installed) and
        ``.to_xarray()`` (when xarray is installed). ``None`` on the ranks other than 0 when `comm` is
        given.

    Raises
    ------
    ValueError
        A bad value, e.g. a layout whose spacing a stop does not clear or a Condition / Sampling
        field out of range: the one-line message naming the parameter and the accepted range.
    TypeError
        A wrong type, e.g. `comm` not an mpi4py communicator.
    OSError
        An output (a checkpoint file) that cannot be written.
    MemoryError
        The run would exceed the memory limit (``Sampling.memory_limit_gib``).
    KeyboardInterrupt
        Ctrl-C: the run is cancelled (its threads stopped) and the call raises; with `checkpoint`
        the finished bins stay there for the next call.

    See Also
    --------
    simulate : The two-beam simulation.
    rank : Evaluate many candidate layouts.
    calibrate : The calibrated V^2 on the sky from this result.

    Examples
    --------
    >>> import pupilxt
    >>> evaluation = pupilxt.evaluate(
    ...     "mroi-fourier", sampling=pupilxt.Sampling(pupil_px=16, realisations=8, bins=4))
    >>> len(evaluation.delta_v2)
    3
    """
    layout_value = _as_layout(layout)
    conditions = _envelope(conditions)
    sampling = Sampling() if sampling is None else sampling
    name = getattr(layout_value, "name", "") or ""
    handle = _processes(comm)
    return _on_root(_run_with_progress(progress, lambda reporter: _pupilxt._evaluate(
        layout_value, conditions, sampling, _flag(curves, "curves"), name,
        "" if checkpoint is None else _os.fspath(checkpoint), reporter, handle, _flag(closure_terms, "closure_terms"),
        _detector(pixel_detector, "pixel_detector"))), comm)


# The telescope-path options' keyword, one text for assign, calibrate, rank and write_oifits.
_PATHS_DOC = ("paths : dict, optional\n"
              "        Per-telescope propagation (docs/assign.md): a dict of the telescope-path table's keys\n"
              "        (``pupilxt schema --table telescope-paths``, the flags of ``pupilxt assign``), read by that\n"
              "        table; default None: its defaults. The keys (from the table):\n" + _pupilxt._telescope_path_keys)


def rank(beams=5, *, grid=1, min_spacing=None, min_baseline=None, gap=None, max_length=None,
         slack=None, candidates=None, conditions=None, sampling=None, top=20, verify=3,
         cache=True, metric="delta_v2", detector=None, magnitudes=None, array=None, target=None, telescopes=None,
         calibrator=None, paths=None, progress=False, comm=None):
    """Rank candidate layouts by their worst crosstalk, as ``pupilxt rank``.

    Candidates: every layout of `beams` beams from the search (`grid`, `min_spacing`, `min_baseline`,
    `gap`, `max_length`, `slack` as in :func:`search`, beam diameters; no length limit: from the
    shortest layout clearing the stop up to the shortest crosstalk-resilient one), or `candidates`.
    Each is screened on term curves; the best `verify` are verified by the full simulation.

    Parameters
    ----------
    beams : int, default 5
        Number of beams of the searched candidates, 2 to 24.
    grid : float or str, default 1
        As in :func:`search`, beam diameters ``d``.
    min_spacing : float or str, optional
        As in :func:`search`, beam diameters ``d``.
    min_baseline : float or str, optional
        As in :func:`search`, beam diameters ``d``.
    gap : float or str, optional
        As in :func:`search`, beam diameters ``d``.
    max_length : float or str, optional
        As in :func:`search`, beam diameters ``d``.
    slack : float or str, optional
        As in :func:`search`, beam diameters ``d``.
    candidates : list, optional
        The candidates instead of the search: layouts (:class:`Layout`, catalogue names, comma
        lists in beam diameters, JSON files).
    conditions : Condition or list of Condition, optional
        The envelope. Default ``[Condition.mroi_worst_case()]``.
    sampling : Sampling, optional
        For the screening curves and the verification. Default ``Sampling()``.
    top : int, default 20
        Candidates listed in full.
    verify : int, default 3
        The best this many verified by the full simulation.
    cache : bool, str or path-like, default True
        The screening cache: True: ``$PUPILXT_CACHE`` or ``~/.cache/pupilxt``; a folder; False (or
        None) for none.
    metric : str, default "delta_v2"
        What the candidates are ranked by (``RankOptions``' ``metric``, ``pupilxt rank --metric``):
        ``"delta_v2"`` the worst delta V^2; ``"closure_phase"`` the worst |closure-phase bias| over
        triangles and conditions (screened by the pairs-of-leaks model, verified by the full
        simulation); ``"both"`` the Pareto layers of the two, with the Pareto front in length and both.
    detector : Detector or dict, optional
        Rank by the worst total error sqrt(bias^2 + sigma^2) at the detector's magnitude
        (``pupilxt rank --magnitude``); a dict is ``Detector(**detector)``. Default None: by the
        worst delta V^2.
    magnitudes : sequence of float, optional
        The winner (smallest worst total error, verified) at each magnitude, ``.winners``
        (``pupilxt rank --magnitudes``); with the default Detector when `detector` is None.
    array : str, path-like or dict, optional
        With `target`: rank by each candidate's best telescope assignment (``pupilxt rank --array
        --target``; :func:`assign`'s `array`); `metric` is then the assignment's (``"absolute"``,
        also when left at ``"delta_v2"``, ``"relative"``, ``"bias"``). Default None.
    target : str, path-like or dict, optional
        As in :func:`assign`, with `array`.
    telescopes : list of str or str, optional
        As in :func:`assign`, with `array`.
    calibrator : str, path-like or dict, optional
        As in :func:`assign`, with `array`.
    {paths}
    progress : bool or callable, default False
        As in :func:`simulate`.
    comm : mpi4py communicator, optional
        As in :func:`simulate`: an mpi4py communicator (``MPI.COMM_WORLD``) sharing the candidates and realisations; only
        rank 0 returns the result, the other ranks get ``None``.

    Returns
    -------
    RankResult or None
        ``.ranking`` (best first), ``.all``, ``.pareto`` (length against worst delta V^2) and
        ``.to_json()`` (the ``pupilxt rank --json`` document). ``None`` on the ranks other than 0
        when `comm` is given.

    Raises
    ------
    ValueError
        A bad value, e.g. ``top=0``, a limit off the grid or an unknown `metric`: the one-line
        message naming the parameter (or the Condition / Sampling field) and the accepted range.
    TypeError
        A wrong type, e.g. `comm` not an mpi4py communicator.
    OSError
        An output (the cache folder) that cannot be written.
    MemoryError
        The run would exceed the memory limit (``Sampling.memory_limit_gib``).
    KeyboardInterrupt
        Ctrl-C: the run is cancelled (its threads stopped) and the call raises; the finished
        screening curves and verifications stay in the cache.

    See Also
    --------
    search : The candidates.
    evaluate : One layout.

    Examples
    --------
    >>> import pupilxt
    >>> result = pupilxt.rank(4, cache=False)  # doctest: +SKIP
    >>> result.ranking[0].evaluation.layout  # doctest: +SKIP
    """
    names, layouts = [], []
    for item in [] if candidates is None else candidates:
        value = _as_layout(item)
        layouts.append(value)
        names.append(getattr(value, "name", "") or "")
    conditions = _envelope(conditions)
    sampling = Sampling() if sampling is None else sampling
    # None: no cache; "": the default folder (the library's rule, as --no-cache and --cache).
    cache_directory = None if cache is False or cache is None else "" if cache is True else (_os.fspath(cache) or None)
    limits = _search_limits(beams, grid, min_spacing, min_baseline, gap, max_length, slack)
    detector_value = _detector(detector)
    magnitude_list = [] if magnitudes is None else [_real(m, "magnitudes") for m in _sequence(magnitudes, "magnitudes")]
    if (array is None) != (target is None):
        raise ValueError(("array" if array is None else "target") + ": is missing (accepted: array and target together)")
    observation = None if array is None else _observation(array, target, telescopes, calibrator, paths)
    if observation is None and (telescopes is not None or calibrator is not None or paths is not None):
        raise ValueError("array: is missing (accepted: telescopes, calibrator and paths with array and target)")
    handle = _processes(comm)
    return _on_root(_run_with_progress(progress, lambda reporter: _pupilxt._rank(
        *limits, layouts, names, conditions, sampling, _integer(top, "top"), _integer(verify, "verify"),
        cache_directory, detector_value, magnitude_list, str(metric), observation, reporter, handle)), comm)


rank.__doc__ = rank.__doc__.replace("{paths}", _PATHS_DOC)


def _detector(value, field="detector"):
    # A dict's bad key or value is named field.key (the library's reader, Detector::from_json).
    if value is None or isinstance(value, Detector):
        return value
    if isinstance(value, dict):
        return _pupilxt._detector_from_dict(value, field)
    raise TypeError(field + ": expected a Detector or a dict, got " + type(value).__name__)


def _sequence(value, field):
    if isinstance(value, (str, bytes, dict)) or not hasattr(value, "__iter__"):
        raise TypeError(field + ": expected a sequence of numbers, got " + type(value).__name__)
    return list(value)


def total_error(evaluation, detector=None, **fields):
    """Bias and detection noise of an evaluation's baselines, as ``pupilxt evaluate --magnitude``.

    Per baseline: the crosstalk bias (worst condition), the detector's sigma(V^2) per observation
    at the measured V^2, the total sqrt(bias^2 + sigma^2) and the crossover magnitude (docs/detector.md).

    Parameters
    ----------
    evaluation : LayoutEvaluation
        From :func:`evaluate`.
    detector : Detector, optional
        Default ``Detector(**fields)``.
    **fields
        Detector fields (magnitude, band, resolution, throughput, read_noise_e, frame_time_ms,
        observation_time_s, telescope_diameter_m, pixels_per_fringe, window_lambda_over_d,
        excess_noise, simulate_pixels), used
        when `detector` is None.

    Returns
    -------
    TotalError
        numpy arrays per baseline: ``.bias``, ``.sigma_v2``, ``.total_error``,
        ``.crossover_magnitude``, ``.spatial_frequency`` (beam diameters), ...; ``.to_json()``.

    Raises
    ------
    ValueError
        A detector field out of its range (the message names it).
    TypeError
        `evaluation` not a LayoutEvaluation, or `detector` given with fields.

    Examples
    --------
    >>> import pupilxt
    >>> e = pupilxt.evaluate("0,2,6", sampling=pupilxt.Sampling(pupil_px=16, realisations=8, bins=4))
    >>> float(pupilxt.total_error(e, magnitude=6).sigma_v2[0]) > 0
    True
    """
    if not isinstance(evaluation, LayoutEvaluation):
        raise TypeError("evaluation: expected a LayoutEvaluation, got " + type(evaluation).__name__)
    if detector is not None and fields:
        raise TypeError("detector: given with detector fields; give one of them")
    value = _detector(detector) if detector is not None else Detector(**fields)
    return _pupilxt._total_error(evaluation, value)


def band_error(layout, conditions=None, sampling=None, *, detector=None, physical=None, pixel_detector=None,
               progress=False, comm=None):
    """Every channel of the detector's band with its own physics, as ``pupilxt evaluate --magnitude M --channels``.

    Each spectral channel of `detector`'s band is simulated in full with the physics of `physical`
    at its wavelength (each condition of the envelope the reference: alpha from r0 ∝ lambda^(6/5),
    every delta ∝ lambda, the pinhole's fixed size), and scored with the detector as that channel
    sees it (the same pixels; docs/detector.md, "The band").

    Parameters
    ----------
    layout : Layout, str, path-like or sequence of float
        As in :func:`evaluate` (positions in beam diameters ``d``).
    conditions : Condition or list of Condition, optional
        The reference envelope. Default ``[Condition.mroi_worst_case()]``.
    sampling : Sampling, optional
        Default ``Sampling()``.
    detector : Detector or dict, optional
        The detector and its band (``--magnitude``, ``--band``, ``--resolution``, ...); a dict is
        ``Detector(**detector)``. Default ``Detector()``.
    physical : dict, str or path-like, optional
        The physical conditions (``pupilxt evaluate --physical``): a dict of ``pupilxt conditions
        --config``'s keys or such a JSON file. Default None: the MROI worst case's.
    pixel_detector : Detector or dict, optional
        As in :func:`evaluate` (``--pixel-detector``): each channel's Monte-Carlo on its pixels.
    progress : bool or callable, default False
        As in :func:`simulate`.
    comm : mpi4py communicator, optional
        As in :func:`simulate`; only rank 0 returns the result, the other ranks get ``None``.

    Returns
    -------
    BandError or None
        ``.channels`` (ChannelError: ``.wavelength_um``, ``.conditions``, ``.evaluation``,
        ``.error``), ``.worst_channel`` per baseline (numpy), ``.worst_baseline``, ``.to_json()``
        (the ``"detector"["band"]`` section of ``pupilxt evaluate --json``). ``None`` on the ranks
        other than 0 when `comm` is given.

    Raises
    ------
    ValueError
        A bad value (a detector or physical field out of range): the message names it.
    TypeError
        A wrong type, e.g. `detector` not a Detector or a dict.
    OSError
        A `physical` file that cannot be read.

    See Also
    --------
    evaluate : One wavelength.
    total_error : One wavelength's bias and noise.

    Examples
    --------
    >>> import pupilxt
    >>> band = pupilxt.band_error("0,2,6", sampling=pupilxt.Sampling(pupil_px=16, realisations=8, bins=4),
    ...                           detector={"magnitude": 6, "resolution": 3})  # doctest: +SKIP
    >>> len(band.channels)  # doctest: +SKIP
    1
    """
    layout_value = _as_layout(layout)
    conditions = _envelope(conditions)
    sampling = Sampling() if sampling is None else sampling
    detector_value = _detector(detector) or Detector()
    if physical is not None and not isinstance(physical, dict):
        try:
            physical = _os.fspath(physical)
        except TypeError:
            raise TypeError(f"physical: expected a dict or a path, got {type(physical).__name__}") from None
    handle = _processes(comm)
    return _on_root(_run_with_progress(progress, lambda reporter: _pupilxt._band_error(
        layout_value, conditions, sampling, detector_value, physical, _detector(pixel_detector, "pixel_detector"),
        reporter, handle)), comm)


# The observation's keywords of the calls that take an evaluation's or a band's point-source
# breakdown onto a resolved object (calibrate, object_band_error): one text.
_OBSERVATION_DOC = """array : str, path-like or dict
        As in :func:`assign` (station positions in metres).
    target : str, path-like or dict
        As in :func:`assign` (diameters and separations in mas, declinations in degrees, hour angles
        in hours, wavelengths in micrometres).
    telescopes : list of str or str, optional
        As in :func:`assign`: station names, telescope k on pupil position k."""


def object_band_error(band, array, target, *, telescopes=None):
    """The band on a resolved object, as ``pupilxt evaluate --magnitude M --channels --array --target``.

    In every channel of `band` (a :func:`band_error` result), the object's ``|V(B/lambda)|^2`` on
    each pair's projected baseline (telescope k on pupil position k) at each observable hour angle,
    through that channel's point-source breakdown to its measured V^2; the bias is measured minus
    own x ``|V|^2`` (the point source's when ``|V| = 1``) and the noise the channel's detector's at
    the measured V^2 (docs/detector.md, "The band on a resolved object"). The channels' deltas are
    the band's physical ones, not per-telescope paths. The target's own wavelengths are replaced by
    the band's channels.

    Parameters
    ----------
    band : BandError
        The result of :func:`band_error` for the layout.
    {observation}

    Returns
    -------
    dict
        The ``"detector"["band"]["object"]`` section of ``pupilxt evaluate --json``: ``target``,
        ``hour_angles_h``, ``channels`` (per channel and baseline the worst condition and hour angle:
        ``v2_object``, ``v2_measured``, ``bias``, ``sigma_v2``, ``total_error``, ``baseline_m``,
        ``telescopes``, ...), ``worst_over_band`` and ``worst``.

    Raises
    ------
    ValueError
        A bad value (an unknown array, station or target model): the message names it.
    TypeError
        A wrong type, e.g. `band` not a :class:`BandError`.

    See Also
    --------
    band_error : The band on a point source.
    calibrate : One wavelength's calibrated V^2 on the object.

    Examples
    --------
    >>> import pupilxt
    >>> band = pupilxt.band_error("0,2,6", detector={"magnitude": 6, "resolution": 10})  # doctest: +SKIP
    >>> pupilxt.object_band_error(band, "chara", "ud:0.6", telescopes="S1,E1,W1")["worst"]  # doctest: +SKIP
    """
    if not isinstance(band, BandError):
        raise TypeError(f"band: expected a BandError, got {type(band).__name__}")
    return _pupilxt._object_band_error(band, _observation(array, target, telescopes, None))


object_band_error.__doc__ = object_band_error.__doc__.replace("{observation}", _OBSERVATION_DOC)


def _named_or_dict(value, field):
    # An array, target or calibrator: a catalogue name, a file's path or a dict of its keys.
    if isinstance(value, dict):
        return value
    try:
        return _os.fspath(value)
    except TypeError:
        raise TypeError(f"{field}: expected a name, a path or a dict, got {type(value).__name__}") from None


def _observation(array, target, telescopes, calibrator, paths=None):
    # What the binding reads (python/src/assign.cpp), named in its errors by the keywords (the keys);
    # `paths` (a dict of the telescope-path table's keys) is read there by the table.
    if isinstance(telescopes, str):
        telescopes = telescopes.split(",")
    elif telescopes is not None and (isinstance(telescopes, (bytes, dict)) or not hasattr(telescopes, "__iter__")
                                     or getattr(telescopes, "ndim", 1) == 0):
        raise TypeError("telescopes: expected station names (a list, or one text with commas), got "
                        + type(telescopes).__name__)
    if paths is not None and not isinstance(paths, dict):
        raise TypeError("paths: expected a dict of telescope-path options, got " + type(paths).__name__)
    return {"array": _named_or_dict(array, "array"),
            "telescopes": [] if telescopes is None else list(telescopes),
            "target": _named_or_dict(target, "target"),
            "calibrator": None if calibrator is None else _named_or_dict(calibrator, "calibrator"),
            "paths": paths}





def assign(layout, array, target, *, telescopes=None, calibrator=None, conditions=None,
           calibrator_conditions=None, calibrator_alpha_factor=None, sampling=None, metric="absolute",
           top=10, exhaustive_beams=9, restarts=200, paths=None, progress=False, checkpoint=None, comm=None):
    """Which telescope feeds which pupil position, as ``pupilxt assign`` (docs/assign.md).

    Every assignment of telescopes to pupil positions ranked by the error of the calibrated V^2 on a
    resolved target. On the sky: V^2 dimensionless, diameters and separations in mas, station
    positions in metres, hour angles in hours, declinations in degrees, wavelengths in micrometres.

    Parameters
    ----------
    layout : Layout, str, path-like or sequence of float
        As in :func:`evaluate` (beam diameters ``d``).
    array : str, path-like or dict
        A catalogue key (``"chara"``, ``"mroi"``), an array JSON file, or a dict of its keys
        (station positions in metres east, north, up).
    target : str, path-like or dict
        The short form ``"point"``, ``"ud:D"``, ``"ld:D:ALPHA"``,
        ``"binary:SEP:PA:RATIO[:D1[:D2]]"`` (D, SEP in mas, PA in degrees east of north), a target
        JSON file, or a dict of the target keys (docs/sky.md): ``model``, ``diameter_mas``,
        ``declination_deg``, ``right_ascension_h`` (OIFITS times), ``hour_angle_min_h``,
        ``hour_angle_max_h``, ``hour_angles``, ``wavelengths_um``, ``min_elevation_deg``, ...; a
        dict's ``model`` may be a short form (``{"model": "ud:2", "declination_deg": 30}``).
        ``hour_angles`` is a count of samples from ``hour_angle_min_h`` to ``hour_angle_max_h``,
        the text of ``--hour-angles`` (``"-2:2:5"``, ``"-2:2"``, ``"1.5"``) or a list or array of
        ascending, evenly spaced hour angles in hours (``numpy.linspace(-2, 2, 5)``, an astropy
        Quantity in hourangle units), read as that range and count.
    telescopes : list of str or str, optional
        Station names, one per beam (a list or ``"S1,S2,..."``). Default None: the array's
        ``default_telescopes``.
    calibrator : str, path-like or dict, optional
        Its model, as `target` (default None: a point source), at the target's pointing.
    conditions : Condition or list of Condition, optional
        The target's envelope. Default ``[Condition.mroi_worst_case()]``.
    calibrator_conditions : Condition or list of Condition, optional
        The calibrator's, one per target condition. Default None.
    calibrator_alpha_factor : float, optional
        Or the calibrator seen with alpha x F (F in [0.1, 10]). Default None. Neither: the target's
        conditions.
    sampling : Sampling, optional
        Default ``Sampling()``; its seed also seeds the local search.
    metric : {"absolute", "relative", "bias", "closure-phase"}, default "absolute"
        Rank by the largest |calibrated - true V^2|, ``"relative"`` (divided by the true V^2),
        ``"bias"`` (a uniform disk's linearised diameter bias, mas) or ``"closure-phase"`` (the
        largest |calibrated - true closure phase| over triangles, degrees; 3 or more beams). The
        calibrated closure phases come as numpy arrays from ``.closure_phases()``.
    top : int, default 10
        Assignments listed.
    exhaustive_beams : int, default 9
        All n! assignments up to this many beams, else a local search.
    restarts : int, default 200
        Random starts of the local search.
    {paths}
    progress : bool or callable, default False
        As in :func:`evaluate`.
    checkpoint : str or path-like, optional
        As in :func:`evaluate`.
    comm : mpi4py communicator, optional
        As in :func:`simulate`: an mpi4py communicator (``MPI.COMM_WORLD``) sharing the realisations of both envelopes; only
        rank 0 returns the result, the other ranks get ``None``.

    Returns
    -------
    AssignResult or None
        ``.best_telescopes`` and ``.worst_telescopes`` (station names by pupil position),
        ``.best_worst_error`` and ``.worst_worst_error`` (V^2), ``.hour_angles_h`` (numpy, hours),
        ``.method``, ``.permutations``, ``.scored``, ``.evaluations`` (the point-source
        :class:`LayoutEvaluation`), ``.brief_report()`` and ``.to_json()`` (the ``pupilxt assign
        --json`` document). ``None`` on the ranks other than 0 when `comm` is given.

    Raises
    ------
    ValueError
        A bad value, e.g. both `calibrator_conditions` and `calibrator_alpha_factor`, an unknown
        station, array or target model: the one-line message naming the parameter
        (``calibrator_alpha_factor``, ``telescopes``, ...) and the accepted range.
    TypeError
        A wrong type, e.g. a station name that is not a string, a number as `target`, `comm` not an
        mpi4py communicator.
    OSError
        A checkpoint file (the target's or the calibrator's) that cannot be written.
    MemoryError
        The run would exceed the memory limit (``Sampling.memory_limit_gib``).
    KeyboardInterrupt
        Ctrl-C: the run is cancelled (its threads stopped) and the call raises; with `checkpoint`
        the finished bins of the target's (and the calibrator's) conditions stay there.

    See Also
    --------
    calibrate : One given assignment, from an :func:`evaluate` result.

    Examples
    --------
    >>> import pupilxt
    >>> result = pupilxt.assign("chara-mirc-x", "chara", "ud:2")  # doctest: +SKIP
    >>> result.best_telescopes  # doctest: +SKIP
    """
    layout_value = _as_layout(layout)
    envelope = _envelope(conditions)
    calibrator_envelope = [] if calibrator_conditions is None else _envelope(calibrator_conditions)
    alpha_factor = "" if calibrator_alpha_factor is None else _pupilxt._decimal(calibrator_alpha_factor,
                                                                                 "calibrator_alpha_factor")
    sampling = Sampling() if sampling is None else sampling
    name = getattr(layout_value, "name", "") or ""
    observation = _observation(array, target, telescopes, calibrator, paths)
    handle = _processes(comm)
    return _on_root(_run_with_progress(progress, lambda reporter: _pupilxt._assign(
        layout_value, envelope, calibrator_envelope, alpha_factor, sampling, observation, metric, _integer(top, "top"),
        _integer(exhaustive_beams, "exhaustive_beams"), _integer(restarts, "restarts"), name,
        "" if checkpoint is None else _os.fspath(checkpoint), reporter, handle)), comm)


assign.__doc__ = assign.__doc__.replace("{paths}", _PATHS_DOC)


def calibrate(evaluation, array, target, *, telescopes=None, calibrator=None, paths=None, as_frame=False,
              progress=False):
    """The calibrated V^2 on a resolved target of one assignment, telescope k on pupil position k.

    From an :func:`evaluate` result, as ``pupilxt evaluate --array --target``: with per-telescope
    propagation (an array with light paths, `paths`' ``delta_model`` ``"auto"``) each snapshot's
    V^2 breakdown comes from the telescopes' stacked simulations at that snapshot's deltas (one per
    condition and simulated snapshot, at the evaluation's sampling: the numbers :func:`assign`
    scores this assignment by); per position, the evaluation's own breakdown (no simulation). The
    hour angles are the target's samples at which it is at least ``min_elevation_deg`` high. With
    ``as_frame=True`` the same figures come as one pandas table, one row per condition x hour
    angle x wavelength x baseline, instead of the nested document.

    Parameters
    ----------
    evaluation : LayoutEvaluation
        The result of :func:`evaluate` for the layout.
    {observation}
    calibrator : str, path-like or dict, optional
        As in :func:`assign`: default a point source.
    {paths}
    as_frame : bool, default False
        True: a pandas DataFrame (needs pandas) with one row per snapshot (condition, hour angle,
        wavelength) and baseline instead of the nested dict.
    progress : bool or callable, default False
        As in :func:`evaluate` (the per-telescope simulations).

    Returns
    -------
    dict or pandas.DataFrame
        The ``calibrated`` section of ``pupilxt evaluate --json``: ``telescopes``, ``worst_error``,
        ``snapshots`` (per hour angle and wavelength: per-baseline true, measured and calibrated V^2,
        sky baselines in metres, the dominant leak, the uniform-disk fit in mas), ``night_fit``,
        ``array``, ``target``. With `as_frame`: the columns ``condition`` (index into the
        conditions), ``hour_angle_h`` (hours), ``wavelength_um`` (micrometres), ``elevation_deg``
        (degrees), ``position_i``, ``position_j`` (pupil positions), ``telescope_i``,
        ``telescope_j`` (station names), ``spatial_frequency`` (beam diameters), ``u_m``, ``v_m``,
        ``sky_baseline_m`` (metres), ``v2_true``, ``v2_measured``, ``v2_measured_stderr``,
        ``v2_calibrator``, ``v2_calibrator_true``, ``v2_calibrated``, ``v2_calibrated_stderr``,
        ``error``, ``relative_error`` (V^2; NaN where the document has null), ``dominant_term`` and
        ``dominant_error``; the document's ``worst_error`` and ``telescopes`` in ``.attrs``.

    Raises
    ------
    ValueError
        A bad value (an unknown array, station or target model; a target's ``hour_angles`` that is
        neither a count, ``"MIN:MAX[:N]"`` nor an evenly spaced list of hours): the one-line message
        naming the parameter (``target.hour_angles``, ...) and the accepted range.
    TypeError
        A wrong type, e.g. `evaluation` not a :class:`LayoutEvaluation`.
    ImportError
        `as_frame` without pandas installed (``apt-get install python3-pandas``).

    See Also
    --------
    assign : Every assignment ranked.

    Examples
    --------
    >>> import pupilxt
    >>> evaluation = pupilxt.evaluate("chara-mirc-x")  # doctest: +SKIP
    >>> pupilxt.calibrate(evaluation, "chara", "ud:2")["worst_error"]  # doctest: +SKIP
    >>> frame = pupilxt.calibrate(evaluation, "chara", "ud:2", as_frame=True)  # doctest: +SKIP
    >>> frame.groupby("hour_angle_h")["error"].max()  # doctest: +SKIP
    """
    as_frame = _flag(as_frame, "as_frame")
    observation = _observation(array, target, telescopes, calibrator, paths)
    document = _run_with_progress(progress, lambda reporter: _pupilxt._calibrate(evaluation, observation, reporter))
    if as_frame:
        return _calibration_frame(document)
    if document["snapshots"] and "triangles" in document["snapshots"][0]:
        document["closure_phases"] = _closure_arrays(document)
    return document


# The calibrated closure phases of a detail document as numpy arrays [snapshot, triangle].
_TRIANGLE_COLUMNS = ("closure_phase_calibrated_deg", "closure_phase_calibrated_stderr_deg", "closure_phase_true_deg",
                     "closure_phase_error_deg", "t3_amplitude_calibrated_stderr",
                     "closure_phase_measured_deg", "closure_phase_calibrator_deg", "t3_amplitude_calibrated",
                     "t3_amplitude_true", "t3_amplitude_relative_error", "longest_baseline_m")


calibrate.__doc__ = calibrate.__doc__.replace("{paths}", _PATHS_DOC).replace("{observation}", _OBSERVATION_DOC)


def _closure_arrays(detail):
    # NaN where the document has null (a non-finite figure).
    import numpy
    snapshots = detail["snapshots"]
    if not snapshots or "triangles" not in snapshots[0]:
        raise ValueError("closure_phases: the result has no closure phases (a layout of 3 or more beams evaluated "
                         "with closure_terms=True, or an assign result)")
    out = {"positions": numpy.array([t["positions"] for t in snapshots[0]["triangles"]], dtype=numpy.int64)}
    for key in ("condition", "hour_angle_h", "wavelength_um"):
        out[key] = numpy.array([s[key] for s in snapshots])
    for key in _TRIANGLE_COLUMNS:
        out[key] = numpy.array([[numpy.nan if t[key] is None else t[key] for t in s["triangles"]] for s in snapshots],
                               dtype=numpy.float64)
    out["worst_closure_phase_error_deg"] = detail["worst_closure_phase_error_deg"]
    return out


def _assign_closure_phases(self, which="best"):
    """The calibrated closure phases of the best (or worst) assignment as numpy arrays.

    The figures of the JSON's ``best`` (or ``worst``) snapshots' ``triangles`` (docs/assign.md,
    "Closure phases on the target"), one row per snapshot and one column per triangle of pupil
    positions; no simulation.

    Parameters
    ----------
    which : {"best", "worst"}, default "best"
        The assignment.

    Returns
    -------
    dict
        ``positions`` (triangles x 3, pupil positions i < j < k); per snapshot (condition x hour
        angle x wavelength, hour angles outer) ``condition``, ``hour_angle_h`` (hours),
        ``wavelength_um`` (micrometres); per snapshot x triangle ``closure_phase_calibrated_deg``,
        ``closure_phase_calibrated_stderr_deg``, ``closure_phase_true_deg``,
        ``closure_phase_error_deg`` (calibrated - true, degrees), ``t3_amplitude_calibrated_stderr``,
        ``closure_phase_measured_deg``, ``closure_phase_calibrator_deg``,
        ``t3_amplitude_calibrated``, ``t3_amplitude_true``, ``t3_amplitude_relative_error`` and
        ``longest_baseline_m`` (metres); and ``worst_closure_phase_error_deg`` (degrees).

    Raises
    ------
    ValueError
        `which` neither "best" nor "worst".

    Examples
    --------
    >>> import pupilxt
    >>> result = pupilxt.assign("chara-mirc-x", "chara", "binary:2:60:0.3")  # doctest: +SKIP
    >>> abs(result.closure_phases()["closure_phase_error_deg"]).max()  # doctest: +SKIP
    """
    if which not in ("best", "worst"):
        raise ValueError("which: '%s' is not an assignment (best or worst)" % (which,))
    return _closure_arrays(self.to_json()[which])


# calibrate(as_frame=True)'s columns: the snapshot's, then the baseline's (null numbers as NaN).
_SNAPSHOT_COLUMNS = ("condition", "hour_angle_h", "wavelength_um", "elevation_deg")
_BASELINE_COLUMNS = ("spatial_frequency", "u_m", "v_m", "sky_baseline_m", "v2_true", "v2_measured",
                     "v2_measured_stderr", "v2_calibrator", "v2_calibrator_true", "v2_calibrated",
                     "v2_calibrated_stderr", "error", "relative_error")


def _calibration_frame(document):
    # One row per snapshot x baseline of a calibrate() document.
    pandas = _optional_module("pandas", "calibrate(as_frame=True)")
    nan = float("nan")
    rows = []
    for snapshot in document["snapshots"]:
        for baseline in snapshot["baselines"]:
            row = {key: snapshot[key] for key in _SNAPSHOT_COLUMNS}
            row["position_i"], row["position_j"] = baseline["positions"]
            row["telescope_i"], row["telescope_j"] = baseline["telescopes"]
            row.update({key: nan if baseline[key] is None else baseline[key] for key in _BASELINE_COLUMNS})
            row["dominant_term"] = baseline["dominant"]["term"]
            error = baseline["dominant"]["error"]
            row["dominant_error"] = nan if error is None else error
            rows.append(row)
    columns = (list(_SNAPSHOT_COLUMNS) + ["position_i", "position_j", "telescope_i", "telescope_j"]
               + list(_BASELINE_COLUMNS) + ["dominant_term", "dominant_error"])
    frame = pandas.DataFrame(rows, columns=columns)
    frame.attrs["worst_error"] = document["worst_error"]
    frame.attrs["telescopes"] = document["telescopes"]
    return frame


# The per-baseline figures an evaluation exports as a table (V^2, dimensionless), keyed by the
# beam pair and the spatial frequency (beam diameters): one list for pandas and xarray, and one
# docstring for both.
_EVALUATION_COLUMNS = ("v2_own", "v2_measured", "delta_v2", "delta_v2_stderr", "dc")
_EXPORT_DOC = """The per-baseline figures as {a_kind}.

    {layout} Needs {module} (not a dependency of pupilxt).

    Returns
    -------
    {kind}
        {rows}

    Raises
    ------
    ImportError
        {module} is not installed (``apt-get install python3-{module}``).

    See Also
    --------
    LayoutEvaluation.to_{other} : The same as {other_kind}.

    Examples
    --------
    >>> {name} = evaluation.to_{module}()  # doctest: +SKIP
    >>> {name}["delta_v2"].max()  # doctest: +SKIP
    """


def _columns_text():
    return ", ".join(f"``{c}``" for c in _EVALUATION_COLUMNS) + " (V^2, dimensionless)"


def _to_pandas(self):
    pandas = _optional_module("pandas", "LayoutEvaluation.to_pandas")
    pairs = self.beam_pairs
    frame = {"beam_i": [p[0] for p in pairs], "beam_j": [p[1] for p in pairs], "spatial_frequency": self.spatial_frequency}
    frame.update({name: getattr(self, name) for name in _EVALUATION_COLUMNS})
    return pandas.DataFrame(frame)


_to_pandas.__doc__ = _EXPORT_DOC.format(
    a_kind="a pandas DataFrame", kind="pandas.DataFrame", module="pandas", name="frame",
    layout="One row per baseline: ``beam_i``, ``beam_j``, ``spatial_frequency`` (beam diameters), "
           + _columns_text() + ".",
    rows="One row per baseline, in the order of ``beam_pairs``.", other="xarray", other_kind="an xarray Dataset")
LayoutEvaluation.to_pandas = _to_pandas


def _condition_from_json(document):
    """The Condition a ``to_json()`` document (or a conditions-file entry) describes.

    Reads what ``Condition.to_json()`` writes. That document states the name (the label when none
    was given) and the per-beam deltas in full, so the condition read back has them set: the same
    physics, though not always ``==`` to the original.

    Parameters
    ----------
    document : dict
        The document: the keys of :class:`Condition` (``alpha``, ``beta`` in beam diameters,
        ``pinhole_radius`` in lambda/d, ..., or ``physical``).

    Returns
    -------
    Condition
        The condition described.

    Raises
    ------
    ValueError
        An unknown key or a bad value (the message names ``condition.<key>`` and the accepted
        range).
    TypeError
        A wrong type.

    See Also
    --------
    Condition.to_json : The document for a run (``beams`` beams).

    Examples
    --------
    >>> import pupilxt
    >>> condition = pupilxt.Condition.from_json({"alpha": 2.0, "beta": 3})
    >>> condition.alpha, condition.beta
    (2.0, 3.0)
    >>> pupilxt.Condition.from_json(condition.to_json()).alpha
    2.0
    """
    return _pupilxt._condition_from_json(document, "condition")


def _sampling_from_json(document):
    """The Sampling a ``to_json()`` document describes.

    The inverse of ``Sampling.to_json()``: ``Sampling.from_json(s.to_json()) == s``; the keys are
    the keywords of :class:`Sampling`.

    Parameters
    ----------
    document : dict
        The document: ``pupil_px``, ``propagation_grid``, ``image_grid``, ``realisations``,
        ``bins``, ``seed``, ``threads``, ``memory_limit_gib`` (any subset).

    Returns
    -------
    Sampling
        The sampling described.

    Raises
    ------
    ValueError
        An unknown key or a bad value (the message names the key and the accepted range).
    TypeError
        A wrong type.

    See Also
    --------
    Sampling.to_json : The document.

    Examples
    --------
    >>> import pupilxt
    >>> sampling = pupilxt.Sampling(pupil_px=16, realisations=8, bins=4)
    >>> pupilxt.Sampling.from_json(sampling.to_json()) == sampling
    True
    """
    return Sampling(**document)


def _layout_from_json(document):
    """The Layout a ``to_json()`` document (or a layout file's object) describes.

    The inverse of ``Layout.to_json()``; positions in beam diameters ``d``.

    Parameters
    ----------
    document : dict
        The document, with a ``positions`` list (beam diameters); other keys of ``to_json()`` are
        allowed.

    Returns
    -------
    Layout
        The layout described.

    Raises
    ------
    ValueError
        No ``positions`` list, or invalid positions (the message names ``layout`` or
        ``layout.positions`` and what is accepted).

    See Also
    --------
    Layout.to_json : The document, with its baselines.

    Examples
    --------
    >>> import pupilxt
    >>> pupilxt.Layout.from_json({"positions": [0, 1, 3]}).positions.tolist()
    [0.0, 1.0, 3.0]
    """
    return _pupilxt._layout_from_json(document, "0.01", "layout")


Condition.from_json = staticmethod(_condition_from_json)
Sampling.from_json = staticmethod(_sampling_from_json)
Layout.from_json = staticmethod(_layout_from_json)


def _to_xarray(self):
    xarray = _optional_module("xarray", "LayoutEvaluation.to_xarray")
    pairs = self.beam_pairs
    return xarray.Dataset(
        {name: ("baseline", getattr(self, name)) for name in _EVALUATION_COLUMNS},
        coords={"beam_i": ("baseline", [p[0] for p in pairs]), "beam_j": ("baseline", [p[1] for p in pairs]),
                "spatial_frequency": ("baseline", self.spatial_frequency)},
        attrs={"layout": ",".join(f"{x:g}" for x in self.layout.positions), "method": self.method,
               "units": "spatial_frequency in beam diameters; V^2 dimensionless"})


_to_xarray.__doc__ = _EXPORT_DOC.format(
    a_kind="an xarray Dataset over the dimension ``baseline``", kind="xarray.Dataset", module="xarray", name="dataset",
    layout="Variables " + _columns_text() + "; coordinates ``beam_i``, ``beam_j``, ``spatial_frequency`` in beam "
           "diameters; attributes ``layout``, ``method`` and ``units``.",
    rows="One entry per baseline along ``baseline``.", other="pandas", other_kind="a pandas DataFrame")
LayoutEvaluation.to_xarray = _to_xarray


# Reprs that say what a result holds (the figures a designer looks for first), and an HTML view
# for Jupyter: the brief report, escaped; per-baseline tables for evaluations.
def _summary(result):
    kind = type(result).__name__
    if kind == "SearchResult":
        return (f"{result.beams} beams, optimal length {result.optimal_length:g} "
                f"({'proven' if result.proven else 'not proven'}), {len(result.layouts)} layouts")
    if kind == "CheckResult":
        state = "satisfied" if result.satisfied else f"{len(result.violations)} violations"
        return f"{result.layout!r}, {state}, optimal length {result.optimal_length}"
    if kind == "SimulationResult":
        return (f"{result.condition.label()}, separation {result.separation:g} d, {result.realisations} "
                f"realisations, {len(result.v2)} spatial frequencies")
    if kind == "LayoutEvaluation":
        worst = result.worst
        return (f"{result.layout!r}, worst delta V^2 {worst['delta_v2']:.4g} +- {worst['delta_v2_stderr']:.2g} "
                f"on beams {worst['beams'][0]}-{worst['beams'][1]} ({result.method})")
    if kind == "RankResult":
        best = result.ranking[0].evaluation if result.ranking else None
        return f"{len(result.all)} candidates" + (f", best {best.layout!r}" if best is not None else "")
    if kind == "AssignResult":
        return (f"best {','.join(result.best_telescopes)} (worst error {result.best_worst_error:.4g}), "
                f"worst {','.join(result.worst_telescopes)} ({result.worst_worst_error:.4g}), "
                f"{result.scored} of {result.permutations} scored")
    return ""


def _repr(self):
    return f"<pupilxt.{type(self).__name__}: {_summary(self)}>"


def _repr_html(self):
    import html
    table = ""
    if isinstance(self, LayoutEvaluation):
        rows = "".join(
            f"<tr><td>{i}-{j}</td><td>{f:g}</td><td>{own:.6g}</td><td>{measured:.6g}</td><td>{d:.4g}</td><td>{e:.2g}</td></tr>"
            for (i, j), f, own, measured, d, e in zip(self.beam_pairs, self.spatial_frequency, self.v2_own,
                                                      self.v2_measured, self.delta_v2, self.delta_v2_stderr))
        table = ("<table><tr><th>beams</th><th>spatial frequency (d)</th><th>V² own</th><th>V² measured</th>"
                 f"<th>ΔV²</th><th>± SE</th></tr>{rows}</table>")
    return (f"<p><b>pupilxt.{type(self).__name__}</b>: {html.escape(_summary(self))}</p>{table}"
            f"<pre>{html.escape(self.brief_report())}</pre>")


def _ranked_repr(self):
    # A ranking entry: a RankedLayout (with its evaluation) or a CandidateSummary (screened figure).
    layout = self.evaluation.layout if isinstance(self, RankedLayout) else self.layout
    worst = self.evaluation.worst["delta_v2"] if isinstance(self, RankedLayout) else self.worst_delta_v2
    return (f"<pupilxt.{type(self).__name__}: #{self.rank} {layout!r}, worst delta V^2 {worst:.4g}"
            f" ({'verified' if self.verified else 'screened'})>")


RankedLayout.__repr__ = _ranked_repr
CandidateSummary.__repr__ = _ranked_repr

for _result in (SearchResult, CheckResult, SimulationResult, LayoutEvaluation, RankResult, AssignResult):
    _result.__repr__ = _repr
    _result._repr_html_ = _repr_html


def _assign_write_oifits(self, path, *, date="2027-01-01", right_ascension_h=None, resolution=None):
    """Write the best assignment's calibrated V^2 as OIFITS 2, as ``pupilxt assign --oifits``.

    The file of ``--oifits``: OI_TARGET, OI_ARRAY, OI_WAVELENGTH and two OI_VIS2 tables (INSNAME
    ``PUPILXT``: calibrated V^2 with crosstalk and its standard error; ``PUPILXT_TRUE``: the
    object's true V^2), the snapshots of the worst condition, written atomically. As on the command
    line the target's coordinates must be stated: its ``declination_deg`` in the `target` given to
    :func:`assign` (the baselines were projected there) and its right ascension there or here.

    Parameters
    ----------
    path : str or path-like
        The file to write (replaced atomically).
    date : str, default "2027-01-01"
        Observing date of the OIFITS times, ``YYYY-MM-DD`` (``--date``).
    right_ascension_h : float, optional
        The target's right ascension, hours in [0, 24) (``--ra``): only the times depend on it.
        Default None: the target's ``right_ascension_h``.
    resolution : float, optional
        Spectral resolution lambda/dlambda of each channel, [1, 1e6] (``--resolution``; only
        EFF_BAND). Default None: 50.

    Returns
    -------
    None
        The file is written.

    Raises
    ------
    ValueError
        A bad `date`, `right_ascension_h` or `resolution`, or the target's coordinates not stated
        (``write_oifits: needs the target's declination``): the message names the keyword.
    TypeError
        A wrong type.
    OSError
        The file cannot be written (nothing is left at `path`).

    See Also
    --------
    LayoutEvaluation.write_oifits : The same for one assignment of an evaluation.

    Examples
    --------
    >>> result = pupilxt.assign("chara-mirc-x", "chara", {"model": "ud:2", "declination_deg": 30,
    ...                         "right_ascension_h": 5.5})  # doctest: +SKIP
    >>> result.write_oifits("best.fits", date="2027-03-01")  # doctest: +SKIP
    """
    _pupilxt._assign_oifits(self, _os.fspath(path), date, _optional_real(right_ascension_h, "right_ascension_h"),
                            _optional_real(resolution, "resolution"))


def _evaluation_write_oifits(self, path, array, target, *, telescopes=None, calibrator=None, date="2027-01-01",
                             right_ascension_h=None, resolution=None, paths=None, progress=False):
    """Write one assignment's calibrated V^2 as OIFITS 2, as ``pupilxt evaluate --array --target --oifits``.

    The assignment of :func:`calibrate` (telescope k on pupil position k) on this evaluation (with
    per-telescope propagation, its stacked simulations); the file as :meth:`AssignResult.write_oifits` writes it. The target's
    declination must be stated in `target`, its right ascension there or as `right_ascension_h`.

    Parameters
    ----------
    path : str or path-like
        The file to write (replaced atomically).
    array : str, path-like or dict
        As in :func:`assign` (station positions in metres).
    target : str, path-like or dict
        As in :func:`assign` (with ``declination_deg`` in degrees; hour angles in hours).
    telescopes : list of str or str, optional
        As in :func:`calibrate`: station names, telescope k on pupil position k.
    calibrator : str, path-like or dict, optional
        As in :func:`assign`: default a point source.
    date : str, default "2027-01-01"
        Observing date of the OIFITS times, ``YYYY-MM-DD`` (``--date``).
    right_ascension_h : float, optional
        The target's right ascension, hours in [0, 24) (``--ra``). Default None: the target's.
    resolution : float, optional
        Spectral resolution lambda/dlambda, [1, 1e6] (``--resolution``). Default None: 50.
    {paths}
    progress : bool or callable, default False
        As in :func:`evaluate` (the per-telescope simulations).

    Returns
    -------
    None
        The file is written (the assignment of telescope k on pupil position k).

    Raises
    ------
    ValueError
        A bad value, or the target's coordinates not stated: the message names the keyword.
    TypeError
        A wrong type (a station name that is not a string, a number as `target`).
    OSError
        The file cannot be written (nothing is left at `path`).

    See Also
    --------
    calibrate : The same figures as a dict or a DataFrame.

    Examples
    --------
    >>> evaluation = pupilxt.evaluate("chara-mirc-x")  # doctest: +SKIP
    >>> evaluation.write_oifits("mirc.fits", "chara", {"model": "ud:2", "declination_deg": 30},
    ...                         right_ascension_h=5.5)  # doctest: +SKIP
    """
    observation = _observation(array, target, telescopes, calibrator, paths)
    _run_with_progress(progress, lambda reporter: _pupilxt._evaluation_oifits(
        self, observation, _os.fspath(path), date, _optional_real(right_ascension_h, "right_ascension_h"),
        _optional_real(resolution, "resolution"), reporter))


_evaluation_write_oifits.__doc__ = _evaluation_write_oifits.__doc__.replace("{paths}", _PATHS_DOC)


def _optional_real(value, field):
    return None if value is None else _real(value, field)


AssignResult.write_oifits = _assign_write_oifits
AssignResult.closure_phases = _assign_closure_phases
LayoutEvaluation.write_oifits = _evaluation_write_oifits


# Value equality of the results: equal when their to_json() documents are, leaving out what
# describes the run rather than its results (the keys tests/python/test_numbers.py leaves out:
# wall times, thread and process counts, cache bookkeeping). Results are not hashable (__hash__ is
# None), as numpy arrays: == compares whole documents, which a hash would have to read in full.
_RUN_KEYS = frozenset({"seconds", "serial_seconds", "timing", "timing_s", "total_wall", "search_seconds",
                       "screening_seconds", "verification_seconds", "evaluation_seconds", "threads", "threads_given", "processes",
                       "cache", "cached", "cache_file", "from_cache"})


def _without_run_keys(document):
    if isinstance(document, dict):
        return {key: _without_run_keys(value) for key, value in document.items() if key not in _RUN_KEYS}
    if isinstance(document, list):
        return [_without_run_keys(value) for value in document]
    return document


def _result_eq(self, other):
    if type(other) is not type(self):
        return NotImplemented
    return _without_run_keys(self.to_json()) == _without_run_keys(other.to_json())


for _result in (SearchResult, CheckResult, SimulationResult, LayoutEvaluation, RankResult, AssignResult):
    _result.__eq__ = _result_eq
    _result.__hash__ = None
