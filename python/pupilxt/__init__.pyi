# Type stubs of the pupilxt package (PEP 561, with py.typed): what mypy checks user code against.
# Units as in the package docstring: lengths and spatial frequencies in beam diameters, the pinhole
# radius in lambda/d, V^2 dimensionless, on the sky mas, metres, hours, degrees and micrometres.
# With comm= (mpi4py) the verbs return None on every rank but the root; the return types below are
# the root's (and those of every call without comm).
# A line "    # fields: NAME" stands for the attributes the binding makes from that parameter table,
# a line "    # attributes: CLASS" for a result class's attributes and shared methods as
# python/attributes.json lists them, "# class: CLASS" for the whole class: the build writes them in
# (cmake/stub.cmake, `pupilxt schema --stub NAME`), so no attribute has a line of its own here.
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
    # attributes: Layout
    name: str
    def __init__(self, positions: Union[str, Sequence[Real], npt.NDArray[Any]], *, grid: Optional[Real] = ...) -> None: ...
    def mirrored(self) -> "Layout": ...
    def canonical(self) -> "Layout": ...
    def to_json(self) -> Dict[str, Any]: ...


class BeamModel:
    atmosphere: "BeamModel"
    classical: "BeamModel"
    gaussian: "BeamModel"


class Condition:
    # fields: condition
    # attributes: Condition
    mode: str
    remove_modes_first: int
    remove_modes_last: int
    @staticmethod
    def mroi_worst_case() -> "Condition": ...
    @staticmethod
    def paper_two_beam() -> "Condition": ...
    def validate(self, beams: int = ..., prefix: str = ...) -> None: ...
    def label(self) -> str: ...
    def to_json(self, beams: Optional[int] = ...) -> Dict[str, Any]: ...


class Sampling:
    # fields: sampling
    # attributes: Sampling
    seed: int
    def validate(self, prefix: str = ...) -> None: ...
    def to_json(self) -> Dict[str, Any]: ...


class Detector:
    # fields: detector
    # attributes: Detector
    band: str
    def photons_per_frame_per_telescope(self) -> float: ...
    def frames_per_observation(self) -> int: ...
    def channel_wavelengths_um(self) -> List[float]: ...
    def pixels(self, longest_baseline_d: float) -> int: ...
    def validate(self) -> None: ...
    def to_json(self) -> Dict[str, Any]: ...


# class: TotalError


# class: ChannelError


# class: BandError


# class: SearchResult


# class: CheckResult


class SimulationResult:
    # attributes: SimulationResult
    def to_csv(self) -> str: ...


# class: TermLeak


# class: BaselineCrosstalk


class LayoutEvaluation:
    # attributes: LayoutEvaluation
    def to_pandas(self) -> Any: ...
    def to_xarray(self) -> Any: ...
    def write_oifits(self, path: PathLike, array: Observation, target: Observation, *,
                     telescopes: Union[str, Sequence[str], None] = ..., calibrator: Optional[Observation] = ...,
                     date: str = ..., right_ascension_h: Optional[Real] = ...,
                     resolution: Optional[Real] = ..., paths: Optional[Mapping[str, Any]] = ...,
                     progress: Progress = ...) -> None: ...


# class: CandidateSummary


# class: RankedLayout


# class: RankResult


class AssignResult:
    # attributes: AssignResult
    def write_oifits(self, path: PathLike, *, date: str = ..., right_ascension_h: Optional[Real] = ...,
                     resolution: Optional[Real] = ...) -> None: ...
    def closure_phases(self, which: str = ...) -> Dict[str, Any]: ...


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
