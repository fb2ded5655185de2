"""oham — the Optimal Homotopy Asymptotic Method for Bingham (magnetorheological) dampers.

A Rust core with NumPy in and out. The damper, eq. (29)–(30) of the paper::

    x'' + 2c ∫0^t μ e^{−μ(t−τ)} x'(τ) dτ + x + α x³ + β sgn(x') + f0 = 0,
    x(0) = A,  x'(0) = v0

    >>> import numpy as np, oham
    >>> m = oham.Model(c=0.1, mu=20.0, alpha=1.0, beta=0.1, f0=0.1, A=5.0, v0=0.1)
    >>> s = oham.simulate(m, t_end=10.0, dt=0.005)      # s.t, s.x, s.v, s.y: NumPy arrays
    >>> f = oham.fit(m, t_end=10.0, refine=1e-9)        # f.eval(np.array([...])), f.max_error

:class:`Model` (also :meth:`Model.from_toml`, :meth:`Model.from_dimensional`),
:func:`simulate` -> :class:`Simulation`, :func:`fit` -> :class:`Fit` with :class:`Piece` s and
:class:`Event` s; :func:`identify` -> :class:`IdentifyReport` (``oham identify``: rig tests
from files or as :class:`Measurement` arrays, or a free-decay record); :func:`response` ->
:class:`Response` (``oham response``: the periodic steady state under a :class:`Harmonic`
forcing ``F cos(Ωt + φ)`` against ``Ω``, through folds). Bad input raises
:class:`InputError` (a ``ValueError``), a failed computation :class:`ComputationError` (a
``RuntimeError``) with ``t_reached`` and the ``partial`` fit.
Every computation releases the GIL.
"""

from ._oham import (
    ComputationError,
    Event,
    Fit,
    Harmonic,
    IdentifyReport,
    InputError,
    Measurement,
    Model,
    Piece,
    Response,
    Simulation,
    __version__,
    fit,
    identify,
    response,
    simulate,
)

__all__ = [
    "ComputationError",
    "Event",
    "Fit",
    "Harmonic",
    "IdentifyReport",
    "InputError",
    "Measurement",
    "Model",
    "Piece",
    "Response",
    "Simulation",
    "__version__",
    "fit",
    "identify",
    "response",
    "simulate",
]
