"""Type stubs of the compiled part of :mod:`oham` (re-exported by ``oham/__init__.py``).

The docstrings with the mathematics live in the extension itself (``help(oham.fit)``).
"""

from os import PathLike
from typing import Any, Literal, Mapping, Optional, Sequence, TypedDict, Union, overload

import numpy as np
import numpy.typing as npt

__version__: str

Law = Literal["paper", "bingham", "herschel-bulkley"]
EventKind = Literal["reversal", "stick", "slip"]
ArrayF64 = npt.NDArray[np.float64]
Ansatz = Union[
    Literal["eq40", "law"],
    Mapping[str, Any],  # {"degree", "rates", "harmonics"} or {"law": {"degree", "terms"}}
]

class InputError(ValueError):
    """Bad input: a value that breaks its rule, an unknown key, an unreadable file."""

    field: Optional[str]
    """The keyword argument (``"mu"``) or a file's dotted key (``"model.mu"``)."""
    value: Optional[str]
    """The value given, as written back."""
    rule: str
    """The rule it breaks."""
    index: Optional[int]
    """For a bad sample of a :class:`Measurement`'s array: its 0-based index."""

class ComputationError(RuntimeError):
    """A computation that failed; ``partial`` is the fit up to ``t_reached``, if any."""

    t_reached: Optional[float]
    partial: Optional[Fit]

class Model:
    """A damper: a validated case of eq. (29)–(30) (see ``help(oham.Model)``)."""

    def __init__(
        self,
        *,
        c: float,
        mu: float,
        alpha: float,
        beta: float,
        f0: float,
        A: float,
        v0: float,
        law: Law = "paper",
        c0: Optional[float] = None,
        consistency: Optional[float] = None,
        flow_index: Optional[float] = None,
        added_mass: Optional[float] = None,
    ) -> None: ...
    @staticmethod
    def from_toml(path: Union[str, PathLike[str]]) -> Model: ...
    @staticmethod
    def from_dimensional(
        *,
        m: float,
        c_bar: float,
        mu_bar: float,
        k: float,
        alpha: float,
        beta: float,
        f0: float,
        A: float,
        v0_bar: float,
    ) -> Model: ...
    @property
    def c(self) -> float: ...
    @property
    def mu(self) -> float: ...
    @property
    def alpha(self) -> float: ...
    @property
    def beta(self) -> float: ...
    @property
    def f0(self) -> float: ...
    @property
    def A(self) -> float: ...
    @property
    def v0(self) -> float: ...
    @property
    def law(self) -> Law: ...
    @property
    def c0(self) -> Optional[float]: ...
    @property
    def consistency(self) -> Optional[float]: ...
    @property
    def flow_index(self) -> Optional[float]: ...
    @property
    def added_mass(self) -> Optional[float]: ...
    @property
    def t_end(self) -> Optional[float]: ...
    def to_dict(self) -> dict[str, Any]: ...
    def __eq__(self, other: object) -> bool: ...

class Event:
    """A velocity reversal, the start of sticking, or the start of slipping."""

    @property
    def t(self) -> float: ...
    @property
    def kind(self) -> EventKind: ...
    @property
    def x(self) -> float: ...
    def to_dict(self) -> dict[str, Any]: ...

class Simulation:
    """The reference solution sampled on ``0, dt, 2dt, …, t_end``."""

    @property
    def t(self) -> ArrayF64: ...
    @property
    def x(self) -> ArrayF64: ...
    @property
    def v(self) -> ArrayF64: ...
    @property
    def y(self) -> ArrayF64: ...
    @property
    def events(self) -> list[Event]: ...
    @property
    def stats(self) -> dict[str, Any]: ...
    def to_dict(self) -> dict[str, Any]: ...
    def to_csv(self) -> str: ...

class Piece:
    """An ansatz segment or a stuck piece of a fit."""

    @property
    def interval(self) -> tuple[float, float]: ...
    @property
    def kind(self) -> Literal["ansatz", "stuck"]: ...
    @property
    def parameters(self) -> dict[str, float]: ...
    @property
    def J(self) -> float: ...
    @property
    def solved(self) -> bool: ...
    @property
    def max_error(self) -> float: ...
    @property
    def start(self) -> tuple[float, float]: ...
    @property
    def termination(self) -> Optional[str]: ...
    @property
    def criterion_cost(self) -> Optional[float]: ...
    def to_dict(self) -> dict[str, Any]: ...

class Fit:
    """The OHAM approximation compared with the reference."""

    @property
    def model(self) -> Model: ...
    @property
    def t(self) -> ArrayF64: ...
    @property
    def x(self) -> ArrayF64: ...
    @property
    def reference(self) -> ArrayF64: ...
    @property
    def pieces(self) -> list[Piece]: ...
    @property
    def events(self) -> list[Event]: ...
    @property
    def reference_events(self) -> list[Event]: ...
    @property
    def complete(self) -> bool: ...
    @property
    def error(self) -> Optional[str]: ...
    @property
    def t_reached(self) -> float: ...
    @property
    def max_error(self) -> float: ...
    @property
    def estimate(self) -> float: ...
    @property
    def J(self) -> float: ...
    @property
    def fits(self) -> int: ...
    @property
    def settings(self) -> dict[str, Any]: ...
    @overload
    def eval(self, t: float) -> float: ...
    @overload
    def eval(self, t: npt.ArrayLike) -> ArrayF64: ...
    def to_latex(self, digits: int = 10) -> str: ...
    def to_mathematica(self, digits: int = 10) -> str: ...
    def to_text(self, digits: int = 10) -> str: ...
    def to_python(self, digits: int = 10) -> str: ...
    def to_dict(self) -> dict[str, Any]: ...

def simulate(
    model: Model,
    t_end: Optional[float] = None,
    *,
    dt: float = 0.25,
    method: Literal["dop853", "rk4"] = "dop853",
    rtol: float = 1e-10,
    h: float = 1e-3,
) -> Simulation: ...
def fit(
    model: Model,
    t_end: Optional[float] = None,
    *,
    refine: Optional[float] = None,
    breakpoints: Optional[Union[Sequence[float], ArrayF64]] = None,
    starts: Optional[int] = None,
    criterion: Optional[Literal["least-squares", "collocation", "galerkin"]] = None,
    method: Optional[Literal["levenberg-marquardt", "gauss-newton"]] = None,
    ansatz: Optional[Ansatz] = None,
    warm_accept: Optional[float] = None,
    screen: Optional[Mapping[str, int]] = None,
    max_pieces: Optional[int] = None,
) -> Fit: ...

class IdentifyReport:
    """The report of :func:`identify`; ``to_dict()`` is the CLI's JSON bit for bit."""

    @property
    def markdown(self) -> str:
        """The report as Markdown."""
    @property
    def files(self) -> list[dict[str, Any]]:
        """Per file: ``file``, ``conditions``, ``samples``, ``scored_from``, ``notes``, ``fits``, ``best``."""
    @property
    def field(self) -> list[dict[str, Any]]:
        """The eq. (4) fits across currents (empty if none was asked)."""
    @property
    def assumption(self) -> str:
        """What the standard errors assume."""
    @property
    def best(self) -> list[str]:
        """The best law by BIC of each file."""
    def to_dict(self) -> dict[str, Any]:
        """The whole report as the CLI's JSON (``oham identify CONFIG --out``)."""

class Measurement:
    """One rig test as arrays ``t, x, F`` (and ``v``), in ``units``, with its conditions."""

    def __init__(
        self,
        t: npt.ArrayLike,
        x: npt.ArrayLike,
        F: npt.ArrayLike,
        v: Optional[npt.ArrayLike] = None,
        *,
        units: Optional[Mapping[Literal["t", "x", "v", "F"], str]] = None,
        skip_cycles: Optional[float] = None,
        skip: Optional[float] = None,
        half_width: Optional[int] = None,
        sign: Optional[Literal["expected", "sgn"]] = None,
        smooth_x: bool = True,
        current: Optional[float] = None,
        field: Optional[float] = None,
        amplitude: Optional[float] = None,
        frequency: Optional[float] = None,
        name: Optional[str] = None,
    ) -> None: ...
    @property
    def t(self) -> ArrayF64: ...
    @property
    def x(self) -> ArrayF64: ...
    @property
    def v(self) -> Optional[ArrayF64]: ...
    @property
    def F(self) -> ArrayF64: ...
    @property
    def units(self) -> dict[str, str]: ...
    @property
    def conditions(self) -> dict[str, float]: ...
    @property
    def name(self) -> Optional[str]: ...
    def __len__(self) -> int: ...

# Eq. (4) across the records: ``{"law": "bingham-body", "parameters": ["fc", "c0"]}``.
FieldRequest = TypedDict("FieldRequest", {"law": str, "parameters": list[str]})

@overload
def identify(
    path: Union[str, PathLike[str]],
    *,
    laws: Optional[Union[str, Sequence[str]]] = None,
) -> IdentifyReport: ...
@overload
def identify(
    *,
    toml: str,
    base_dir: Optional[Union[str, PathLike[str]]] = None,
    laws: Optional[Union[str, Sequence[str]]] = None,
) -> IdentifyReport: ...
@overload
def identify(
    *,
    measurements: Sequence[Measurement],
    laws: Optional[Union[str, Sequence[str]]] = None,
    field: Optional[FieldRequest] = None,
) -> IdentifyReport:
    """``oham identify``: a config file, ``toml=`` text with globs relative to ``base_dir``, or
    :class:`Measurement` s in memory."""

class Harmonic:
    """The harmonic forcing ``F cos(Ωt + φ)`` (see ``help(oham.Harmonic)``)."""

    def __init__(self, amplitude: float, frequency: float, phase: float = 0.0) -> None: ...
    @property
    def amplitude(self) -> float: ...
    @property
    def frequency(self) -> float: ...
    @property
    def phase(self) -> float: ...
    def to_dict(self) -> dict[str, Any]: ...
    def __eq__(self, other: object) -> bool: ...

class Response:
    """The frequency response: arrays over the points of the curve, in arclength order."""

    @property
    def omega(self) -> ArrayF64: ...
    @property
    def amplitude(self) -> ArrayF64: ...
    @property
    def phase(self) -> ArrayF64: ...
    @property
    def stuck_fraction(self) -> ArrayF64: ...
    @property
    def peak_force(self) -> ArrayF64: ...
    @property
    def periodic(self) -> npt.NDArray[np.bool_]: ...
    @property
    def stable(self) -> npt.NDArray[np.bool_]: ...
    @property
    def branch(self) -> npt.NDArray[np.int64]: ...
    @property
    def turning_point(self) -> npt.NDArray[np.bool_]: ...
    @property
    def multipliers(self) -> npt.NDArray[np.complex128]:
        """Floquet multipliers, shape ``(n, 3)``, NaN where no periodic state was found."""
    @property
    def oham_error(self) -> npt.NDArray[np.float64]:
        """OHAM over one steady period: max error against shooting (NaN: not fitted)."""
    @property
    def oham_error_estimate(self) -> npt.NDArray[np.float64]: ...
    @property
    def oham_periodicity(self) -> npt.NDArray[np.float64]: ...
    @property
    def notes(self) -> list[Optional[str]]: ...
    @property
    def monodromy(self) -> list[Optional[str]]:
        """How each point's multipliers were computed: "variational" or "finite-difference"."""
    @property
    def complete(self) -> bool: ...
    def to_dict(self) -> dict[str, Any]:
        """The CLI's JSON (``oham response CONFIG --omega FROM:TO:N --out``)."""
    def __len__(self) -> int: ...

def response(
    model: Model,
    forcing: Optional[Harmonic] = None,
    *,
    omega: Optional[tuple[float, float, int]] = None,
    oham: bool = False,
) -> Response:
    """``oham response``: the periodic steady state against ``Ω`` by continuation."""
