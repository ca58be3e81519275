# Type stubs of the pupilxt package (PEP 561, with py.typed): what mypy checks user code against.
# Units as in the package docstring: lengths and spatial frequencies in beam diameters, the pinhole
# radius in lambda/d, V^2 dimensionless, on the sky mas, metres, hours, degrees and micrometres.
# With comm= (mpi4py) the verbs return None on every rank but the root; the return types below are
# the root's (and those of every call without comm).
# A line "    # fields: NAME" stands for the attributes the binding makes from that parameter table:
# the build writes them in (cmake/stub.cmake, `pupilxt schema --stub NAME`), so the staged and
# installed stub declares each table field without a line of its own here.
import os
from typing import Any, Callable, ClassVar, Dict, Iterable, List, Literal, Mapping, Optional, Sequence, Tuple, Union, overload

import numpy as np
import numpy.typing as npt

__version__: str
__all__: List[str]

Real = Union[int, float, np.integer, np.floating, str, Any]  # Any: an astropy Quantity
FloatArray = npt.NDArray[np.float64]
PathLike = Union[str, "os.PathLike[str]"]
LayoutLike = Union["Layout", str, "os.PathLike[str]", Sequence[Real], npt.NDArray[Any]]
Progress = Union[bool, Callable[[str, int, int], Any], None]


class Layout:
    name: str
    def __init__(self, positions: Union[str, Sequence[Real], npt.NDArray[Any]], *, grid: Optional[Real] = ...) -> None: ...
    @property
    def positions(self) -> FloatArray: ...
    @property
    def marks(self) -> List[int]: ...
    @property
    def grid(self) -> float: ...
    @property
    def beam_count(self) -> int: ...
    @property
    def length(self) -> float: ...
    @property
    def min_spacing(self) -> float: ...
    @property
    def min_baseline(self) -> float: ...
    @property
    def min_gap(self) -> float: ...
    @property
    def non_redundant(self) -> bool: ...
    @property
    def baselines(self) -> List[Tuple[int, int, float]]: ...
    def mirrored(self) -> "Layout": ...
    def canonical(self) -> "Layout": ...
    def to_json(self) -> Dict[str, Any]: ...
    @staticmethod
    def from_json(document: Mapping[str, Any]) -> "Layout": ...
    def __eq__(self, other: object) -> bool: ...
    def __hash__(self) -> int: ...


class BeamModel:
    atmosphere: "BeamModel"
    classical: "BeamModel"
    gaussian: "BeamModel"


class Condition:
    # fields: condition
    mode: str
    remove_modes_first: int
    remove_modes_last: int
    def __init__(self, **fields: Any) -> None: ...
    @staticmethod
    def mroi_worst_case() -> "Condition": ...
    @staticmethod
    def paper_two_beam() -> "Condition": ...
    def validate(self, beams: int = ..., prefix: str = ...) -> None: ...
    def label(self) -> str: ...
    def to_json(self, beams: Optional[int] = ...) -> Dict[str, Any]: ...
    @staticmethod
    def from_json(document: Mapping[str, Any]) -> "Condition": ...
    def __eq__(self, other: object) -> bool: ...
    def __hash__(self) -> int: ...


class Sampling:
    # fields: sampling
    seed: int
    def __init__(self, **fields: Any) -> None: ...
    def validate(self, prefix: str = ...) -> None: ...
    def to_json(self) -> Dict[str, Any]: ...
    @staticmethod
    def from_json(document: Mapping[str, Any]) -> "Sampling": ...
    def __eq__(self, other: object) -> bool: ...
    def __hash__(self) -> int: ...


class Detector:
    # fields: detector
    band: str
    def __init__(self, **fields: Any) -> None: ...
    def photons_per_frame_per_telescope(self) -> float: ...
    def frames_per_observation(self) -> int: ...
    def channel_wavelengths_um(self) -> List[float]: ...
    def pixels(self, longest_baseline_d: float) -> int: ...
    def validate(self) -> None: ...
    def to_json(self) -> Dict[str, Any]: ...
    def __eq__(self, other: object) -> bool: ...
    def __hash__(self) -> int: ...


class TotalError:
    detector: Detector
    beam_pairs: List[Tuple[int, int]]
    spatial_frequency: FloatArray
    v2: FloatArray
    bias: FloatArray
    sigma_v2: FloatArray
    sigma_v2_frame: FloatArray
    total_error: FloatArray
    crossover_magnitude: FloatArray
    photon_bias_removed: FloatArray
    read_bias_removed: FloatArray
    pixels: int
    worst_total_error: float
    def brief_report(self) -> str: ...
    def to_json(self) -> Dict[str, Any]: ...


class ChannelError:
    wavelength_um: float
    conditions: List[Condition]
    evaluation: "LayoutEvaluation"
    error: TotalError


class BandError:
    channels: List[ChannelError]
    worst_channel: npt.NDArray[np.int32]
    worst_baseline: int
    def brief_report(self) -> str: ...
    def to_json(self) -> Dict[str, Any]: ...


class SearchResult:
    optimal_length: float
    proven: bool
    layouts: List[Layout]
    truncated_by_limit: bool
    beams: int
    nodes: int
    seconds: float
    threads: int
    def brief_report(self) -> str: ...
    def to_json(self) -> Dict[str, Any]: ...
    def __eq__(self, other: object) -> bool: ...
    __hash__: ClassVar[None]  # type: ignore[assignment]


class CheckResult:
    layout: Layout
    violations: List[str]
    satisfied: bool
    optimal_length: Optional[float]
    def brief_report(self) -> str: ...
    def to_json(self) -> Dict[str, Any]: ...
    def __eq__(self, other: object) -> bool: ...
    __hash__: ClassVar[None]  # type: ignore[assignment]


class SimulationResult:
    condition: Condition
    sampling: Sampling
    separation: float
    realisations: int
    bins: int
    propagation_grid: int
    image_grid: int
    spatial_frequency: FloatArray
    v2: FloatArray
    v2_stderr: FloatArray
    v2_bins: FloatArray
    wall_seconds: float
    def brief_report(self) -> str: ...
    def to_csv(self) -> str: ...
    def to_json(self) -> Dict[str, Any]: ...
    def __eq__(self, other: object) -> bool: ...
    __hash__: ClassVar[None]  # type: ignore[assignment]


class TermLeak:
    beam_i: int
    beam_j: int
    centre: float
    offset: float
    delta_v2: float
    delta_v2_stderr: float


class BaselineCrosstalk:
    beam_i: int
    beam_j: int
    spatial_frequency: float
    v2_own: float
    v2_measured: float
    delta_v2: float
    delta_v2_stderr: float
    dc: float
    baselines: List[TermLeak]
    mirrored: List[TermLeak]
    def to_json(self) -> Dict[str, Any]: ...


class LayoutEvaluation:
    name: str
    layout: Layout
    method: str
    baselines: List[BaselineCrosstalk]
    baseline_condition: List[int]
    beam_pairs: List[Tuple[int, int]]
    spatial_frequency: FloatArray
    v2_own: FloatArray
    v2_measured: FloatArray
    delta_v2: FloatArray
    delta_v2_stderr: FloatArray
    dc: FloatArray
    worst: Dict[str, Any]
    seconds: float
    def brief_report(self) -> str: ...
    def to_json(self) -> Dict[str, Any]: ...
    def to_pandas(self) -> Any: ...
    def to_xarray(self) -> Any: ...
    @property
    def curves(self) -> List[Dict[str, Any]]: ...
    def write_oifits(self, path: PathLike, array: Observation, target: Observation, *,
                     telescopes: Union[str, Sequence[str], None] = ..., calibrator: Optional[Observation] = ...,
                     date: str = ..., right_ascension_h: Optional[Real] = ...,
                     resolution: Optional[Real] = ..., paths: Optional[Mapping[str, Any]] = ...,
                     progress: Progress = ...) -> None: ...
    def __eq__(self, other: object) -> bool: ...
    __hash__: ClassVar[None]  # type: ignore[assignment]
    @property
    def triangles(self) -> Dict[str, Any]: ...


class CandidateSummary:
    layout: Layout
    worst_delta_v2: float
    worst_beams: Tuple[int, int]
    rank: int
    verified: bool
    worst_total_error: float
    worst_sigma_v2: float
    total_error_at_magnitudes: FloatArray
    worst_closure_phase_bias_deg: float
    worst_triangle: Tuple[int, int, int]
    pareto_layer: int


class RankedLayout:
    evaluation: LayoutEvaluation
    screened_worst_delta_v2: float
    rank: int
    verified: bool
    error: Optional[TotalError]
    screened_worst_closure_phase_bias_deg: float


class RankResult:
    ranking: List[RankedLayout]
    all: List[CandidateSummary]
    pareto: List[CandidateSummary]
    pareto_noise: List[CandidateSummary]
    winners: List[CandidateSummary]
    magnitudes: FloatArray
    screening_seconds: float
    verification_seconds: float
    def brief_report(self) -> str: ...
    def to_json(self) -> Dict[str, Any]: ...
    def __eq__(self, other: object) -> bool: ...
    __hash__: ClassVar[None]  # type: ignore[assignment]


class AssignResult:
    best_telescopes: List[str]
    worst_telescopes: List[str]
    best_worst_error: float
    worst_worst_error: float
    hour_angles_h: FloatArray
    method: str
    permutations: int
    scored: int
    evaluations: List[LayoutEvaluation]
    def brief_report(self) -> str: ...
    def to_json(self) -> Dict[str, Any]: ...
    def write_oifits(self, path: PathLike, *, date: str = ..., right_ascension_h: Optional[Real] = ...,
                     resolution: Optional[Real] = ...) -> None: ...
    def closure_phases(self, which: str = ...) -> Dict[str, Any]: ...
    def __eq__(self, other: object) -> bool: ...
    __hash__: ClassVar[None]  # type: ignore[assignment]


Conditions = Union[Condition, Iterable[Condition], None]
Observation = Union[str, "os.PathLike[str]", Mapping[str, Any]]


def search(beams: int, *, grid: Real = ..., min_spacing: Optional[Real] = ..., min_baseline: Optional[Real] = ...,
           gap: Optional[Real] = ..., max_length: Optional[Real] = ..., slack: Optional[Real] = ...,
           limit: Optional[int] = ..., threads: int = ...) -> SearchResult: ...
def check(layout: LayoutLike, *, grid: Real = ..., min_spacing: Optional[Real] = ..., min_baseline: Optional[Real] = ...,
          gap: Optional[Real] = ..., optimum: str = ..., threads: int = ...) -> CheckResult: ...
def layout(argument: PathLike, *, grid: Optional[Real] = ...) -> Layout: ...
def catalogue() -> List[Dict[str, Any]]: ...
def conditions_from_physical(*, telescope_diameter_m: Real = ..., seeing_fwhm_arcsec: Real = ...,
                             r0_at_500nm_m: Real = ..., seeing_factor: Real = ..., wavelength_um: Real = ...,
                             zenith_angle_deg: Real = ..., legs: Optional[Sequence[Mapping[str, Any]]] = ...,
                             **condition: Any) -> Condition: ...
def physical_to_dimensionless(**physical: Any) -> Dict[str, Any]: ...
def simulate(condition: Optional[Condition] = ..., sampling: Optional[Sampling] = ..., *, separation: Real = ...,
             progress: Progress = ..., comm: Any = ...) -> SimulationResult: ...
def evaluate(layout: LayoutLike, conditions: Conditions = ..., sampling: Optional[Sampling] = ..., *,
             curves: bool = ..., progress: Progress = ..., checkpoint: Optional[PathLike] = ...,
             comm: Any = ..., closure_terms: bool = ...,
             pixel_detector: Union[Detector, Mapping[str, Any], None] = ...) -> LayoutEvaluation: ...
def rank(beams: int = ..., *, grid: Real = ..., min_spacing: Optional[Real] = ..., min_baseline: Optional[Real] = ...,
         gap: Optional[Real] = ..., max_length: Optional[Real] = ..., slack: Optional[Real] = ...,
         candidates: Optional[Iterable[LayoutLike]] = ..., conditions: Conditions = ...,
         sampling: Optional[Sampling] = ..., top: int = ..., verify: int = ...,
         cache: Union[bool, PathLike, None] = ..., metric: str = ..., detector: Union[Detector, Mapping[str, Any], None] = ...,
         magnitudes: Optional[Sequence[Real]] = ..., array: Optional[Observation] = ...,
         target: Optional[Observation] = ..., telescopes: Union[str, Sequence[str], None] = ...,
         calibrator: Optional[Observation] = ..., paths: Optional[Mapping[str, Any]] = ...,
         progress: Progress = ..., comm: Any = ...) -> RankResult: ...
def total_error(evaluation: LayoutEvaluation, detector: Union[Detector, Mapping[str, Any], None] = ...,
                **fields: Any) -> TotalError: ...
def band_error(layout: LayoutLike, conditions: Conditions = ..., sampling: Optional[Sampling] = ..., *,
               detector: Union[Detector, Mapping[str, Any], None] = ...,
               physical: Union[Mapping[str, Any], PathLike, None] = ...,
               pixel_detector: Union[Detector, Mapping[str, Any], None] = ...,
               progress: Progress = ..., comm: Any = ...) -> BandError: ...
def object_band_error(band: BandError, array: Observation, target: Observation, *,
                      telescopes: Union[str, Sequence[str], None] = ...) -> Dict[str, Any]: ...
def assign(layout: LayoutLike, array: Observation, target: Observation, *,
           telescopes: Union[str, Sequence[str], None] = ..., calibrator: Optional[Observation] = ...,
           conditions: Conditions = ..., calibrator_conditions: Conditions = ...,
           calibrator_alpha_factor: Optional[Real] = ..., sampling: Optional[Sampling] = ..., metric: str = ...,
           top: int = ..., exhaustive_beams: int = ..., restarts: int = ...,
           paths: Optional[Mapping[str, Any]] = ..., progress: Progress = ...,
           checkpoint: Optional[PathLike] = ..., comm: Any = ...) -> AssignResult: ...
@overload
def calibrate(evaluation: LayoutEvaluation, array: Observation, target: Observation, *,
              telescopes: Union[str, Sequence[str], None] = ..., calibrator: Optional[Observation] = ...,
              paths: Optional[Mapping[str, Any]] = ..., as_frame: Literal[False] = ..., progress: Progress = ...) -> Dict[str, Any]: ...
@overload
def calibrate(evaluation: LayoutEvaluation, array: Observation, target: Observation, *,
              telescopes: Union[str, Sequence[str], None] = ..., calibrator: Optional[Observation] = ...,
              paths: Optional[Mapping[str, Any]] = ..., as_frame: Literal[True], progress: Progress = ...) -> Any: ...  # a pandas.DataFrame
@overload
def calibrate(evaluation: LayoutEvaluation, array: Observation, target: Observation, *,
              telescopes: Union[str, Sequence[str], None] = ..., calibrator: Optional[Observation] = ...,
              paths: Optional[Mapping[str, Any]] = ..., as_frame: bool = ..., progress: Progress = ...) -> Any: ...  # the dict or the DataFrame
