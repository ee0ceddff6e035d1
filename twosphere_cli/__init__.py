"""twosphere: the mean swimming velocity of a two-sphere swimmer at intermediate Reynolds number.

The Oseen, Oseen* and Oseen-Dipole models of Felderhof [1]_, solved in the first-harmonic
approximation, by harmonic balance of any order, and exactly; and, not the paper's, the
extension model ``oseen-dipole-streaming`` (unsteady drag and steady streaming), which
reverses the swimming direction at high frequency as Navier-Stokes does
(docs/navier-stokes.md).

Quick start::

    >>> import twosphere_cli as ts
    >>> round(ts.velocity(xi=0.5, delta=3.5, eps=2, R=3.117), 7)
    0.0088452
    >>> round(ts.velocity(xi=0.5, delta=3.5, eps=2, R=3.117, method="exact"), 7)
    0.0085855

A model (:data:`MODELS`) or a method (:data:`METHODS`) is given by its name or as an
object.  Every result carries a per-point :class:`Status`; :func:`velocity` warns
(:class:`TrustWarning`) when a value is not to be trusted.

References
----------
.. [1] B. U. Felderhof, "Optimizing the mean swimming velocity of a model two-sphere
   swimmer", arXiv:2206.05272 (2022).
"""

from __future__ import annotations

import warnings as _warnings
from importlib import metadata as _metadata

import numpy as _np

from .errors import ParameterError
from .physics.parameters import Swimmer, speed_from_velocity_function
from .physics.models import MODELS, Model, OseenModel, get_model, register_model
from .solvers import (METHODS, UNTRUSTED, ExactPeriodic, FirstHarmonic, HarmonicBalance,
                      Method, ScalingForm, Solution, Status, solve, status_notes)

try:
    __version__ = _metadata.version("twosphere")
except _metadata.PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0+unknown"

#: The studies as DataFrames (:mod:`twosphere_cli.api`), imported on first use.
_STUDIES = ("sweep", "optimize", "expand", "power", "navier_stokes", "run_case")
__all__ = [
    # models and methods (registries, by name or as objects)
    "MODELS", "METHODS", "Model", "OseenModel", "get_model", "register_model", "Method",
    "FirstHarmonic", "HarmonicBalance", "ExactPeriodic",
    # the swimmer, the solution and its status
    "Swimmer", "Solution", "ScalingForm", "Status", "UNTRUSTED", "status_notes",
    "TrustWarning", "ParameterError",
    # arrays in, arrays out
    "solve", "solution", "velocity", "mean_swimming_speed", "speed_from_velocity_function",
    *_STUDIES, "__version__",
]


def __getattr__(name):
    if name in _STUDIES:
        from . import api  # lazy: pandas and the resolver only for the DataFrame studies

        return getattr(api, name)
    raise AttributeError(f"module 'twosphere_cli' has no attribute {name!r}")


class TrustWarning(UserWarning):
    """Some points of a result are not to be trusted (see ``Solution.notes``)."""


def solution(*, xi, delta, eps, R, sigma_a=1.0, sigma_b=1.0, model="oseen-dipole",
             method="first-harmonic", **options) -> Solution:
    """The whole :class:`Solution` (``V``, the Fourier coefficients of ``U_sw(t)``, the
    per-point ``status`` and ``notes``, ...) for the parameters of :func:`velocity`."""
    swimmer = Swimmer.from_groups(xi=xi, delta=delta, eps=eps, R=R, sigma_a=sigma_a,
                                  sigma_b=sigma_b)
    return solve(swimmer, model, method, **options)


def _plain(value):
    value = _np.asarray(value, dtype=float) + 0.0  # + 0.0 turns -0.0 into 0.0
    return float(value) if value.ndim == 0 else value


def _warn_untrusted(result: Solution) -> None:
    untrusted = ~result.converged
    if _np.any(untrusted):
        notes = result.notes[untrusted]
        first = str(notes.flat[0])
        _warnings.warn(f"{int(untrusted.sum())} of {untrusted.size} point(s) not to be "
                       f"trusted ({first}); see solution(...).notes", TrustWarning,
                       stacklevel=3)


def velocity(*, xi, delta, eps, R, sigma_a=1.0, sigma_b=1.0, model="oseen-dipole",
             method="first-harmonic", **options):
    """Velocity function ``V = mean(U_sw)/(a omega)`` (Eq. 1.2).

    Parameters
    ----------
    xi, delta, eps : array_like
        ``b/a``, ``d/a`` and ``f/a`` (Eq. 4.4); the spheres may not overlap,
        ``eps <= delta - 1 - xi``.
    R : array_like
        Scale number ``a^2 omega rho / eta``.
    sigma_a, sigma_b : array_like
        ``rho_a/rho`` and ``rho_b/rho``.
    model, method : str, Model or Method
        A name in :data:`MODELS` (``"oseen"``, ``"oseen-star"``, ``"oseen-dipole"``, ...)
        or a :class:`Model`; ``"first-harmonic"``, ``"harmonics"``, ``"exact"`` or a method.
    **options
        Options of the method, e.g. ``harmonics=12`` or ``rtol=1e-12``.

    Returns
    -------
    float or numpy.ndarray
        A float for scalar input, else an array of the broadcast shape.

    Warns
    -----
    TrustWarning
        When a point is not to be trusted (:func:`solution` gives every point's notes).

    Raises
    ------
    ValueError
        For a parameter out of range (naming it and the range), overlapping spheres, an
        unknown model or method, or an option the method does not take.

    Examples
    --------
    >>> velocity(xi=0.5, delta=3.5, eps=[0.5, 1, 2], R=3.117).round(6)
    array([0.000559, 0.002259, 0.008845])
    """
    result = solution(xi=xi, delta=delta, eps=eps, R=R, sigma_a=sigma_a, sigma_b=sigma_b,
                      model=model, method=method, **options)
    _warn_untrusted(result)
    return _plain(result.V)


def mean_swimming_speed(*, a, b, d, f, eta, rho, rho_a, rho_b, omega, model="oseen-dipole",
                        method="first-harmonic", **options):
    """Mean swimming speed ``V a omega`` in the units of the input (Eq. 1.2): dimensional
    arguments in one consistent system (e.g. SI), positive from sphere 1 (radius ``a``)
    towards sphere 2; ``model``, ``method``, ``options`` as in :func:`velocity`."""
    swimmer = Swimmer.from_units(a=a, b=b, d=d, f=f, eta=eta, rho=rho, rho_a=rho_a, rho_b=rho_b,
                                 omega=omega)
    result = solve(swimmer, model, method, **options)
    _warn_untrusted(result)
    return _plain(speed_from_velocity_function(result.V, swimmer))
