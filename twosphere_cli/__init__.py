"""twosphere: the mean swimming velocity of a two-sphere swimmer at intermediate Reynolds number.

The physics is B. U. Felderhof, *Optimizing the mean swimming velocity of a model two-sphere
swimmer* (arXiv 2206.05272): the Oseen, Oseen* and Oseen-Dipole models, solved in the
first-harmonic approximation, by harmonic balance of any order, and exactly.  Beside them,
not the paper's: an extension model, ``oseen-dipole-streaming``, with the unsteady drag of
each sphere and the steady streaming between them, which reverses the swimming direction
at high frequency as small-amplitude Navier-Stokes computations do (docs/navier-stokes.md).

Quick start::

    >>> import twosphere_cli as ts
    >>> round(ts.velocity(xi=0.5, delta=3.5, eps=2, R=3.117), 7)
    0.0088452
    >>> round(ts.velocity(xi=0.5, delta=3.5, eps=2, R=3.117, method="exact"), 7)
    0.0085855

Models are registered in :data:`MODELS` (name -> :class:`Model`), methods in
:data:`METHODS` (name -> class, options as in :func:`scipy.integrate.solve_ivp`): a model
or a method is given by its name or as an object.  Every result carries a per-point
:class:`Status`; :func:`velocity` warns (:class:`TrustWarning`) when a value is not to be
trusted.

Layers (each imports only those below it): ``data`` (package data and their loaders),
``physics`` (the swimmer's groups, units and validity; models, Fourier moments, the
single-sphere streaming), ``solvers`` (the three methods; the small-amplitude
Navier-Stokes solver), ``studies``
(sweeps, optimization, expansions, power), then the case files, figures and the CLI.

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

__all__ = [
    # models and methods (registries, by name or as objects)
    "MODELS", "METHODS", "Model", "OseenModel", "get_model", "register_model", "Method",
    "FirstHarmonic", "HarmonicBalance", "ExactPeriodic",
    # the swimmer, the solution and its status
    "Swimmer", "Solution", "ScalingForm", "Status", "UNTRUSTED", "status_notes",
    "TrustWarning", "ParameterError",
    # arrays in, arrays out
    "solve", "solution", "velocity", "mean_swimming_speed", "speed_from_velocity_function",
    # the studies as DataFrames (twosphere_cli.api)
    "sweep", "optimize", "expand", "power", "navier_stokes", "run_case",
    "__version__",
]

#: The DataFrame studies of :mod:`twosphere_cli.api`, imported on first use (they need
#: pandas and the study tables; ``import twosphere_cli`` stays light).
_STUDIES = ("sweep", "optimize", "expand", "power", "navier_stokes", "run_case")


def __getattr__(name):
    if name in _STUDIES:
        from . import api  # lazy: pandas and the resolver only for the DataFrame studies

        return getattr(api, name)
    raise AttributeError(f"module 'twosphere_cli' has no attribute {name!r}")


class TrustWarning(UserWarning):
    """Some points of a result are not to be trusted (see ``Solution.notes``)."""


def solution(*, xi, delta, eps, R, sigma_a=1.0, sigma_b=1.0, model="oseen-dipole",
             method="first-harmonic", **options) -> Solution:
    """The whole solution for the dimensionless groups (vectorized by broadcasting).

    Parameters are those of :func:`velocity`.  The returned :class:`Solution` carries ``V``,
    the Fourier coefficients of ``U_sw(t)``, an error estimate, the per-point ``status``,
    ``converged`` and ``notes`` and, for ``first-harmonic``, the scaling form (``A, B, C,
    R_x, V_x``, half width) and the moments.
    """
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
    model : str or Model
        A name in :data:`MODELS` (``"oseen"``, ``"oseen-star"``, ``"oseen-dipole"``, ...) or
        a :class:`Model`.
    method : str or Method
        ``"first-harmonic"``, ``"harmonics"``, ``"exact"`` or a method object.
    **options
        Options of the method, e.g. ``harmonics=12`` for ``"harmonics"`` or ``rtol=1e-12``
        for ``"exact"``.

    Returns
    -------
    float or numpy.ndarray
        A float for scalar input, else an array of the broadcast shape.

    Warns
    -----
    TrustWarning
        When a point is not to be trusted (not converged, below the rounding floor, not
        finite); :func:`solution` gives the status and notes of every point.

    Raises
    ------
    ValueError
        For a parameter outside its range or not a number (naming it and the range),
        overlapping spheres, an unknown model or method, or an option the method does not
        take.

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
    """Mean swimming speed ``V a omega`` in the units of the input (Eq. 1.2).

    All arguments are dimensional, in one consistent system of units (e.g. SI: m, Pa s,
    kg/m^3, rad/s).  Positive speed is along the axis from sphere 1 (radius ``a``) to
    sphere 2.  ``model``, ``method`` and ``options`` as in :func:`velocity` (and the same
    :class:`TrustWarning`).
    """
    swimmer = Swimmer.from_units(a=a, b=b, d=d, f=f, eta=eta, rho=rho, rho_a=rho_a, rho_b=rho_b,
                                 omega=omega)
    result = solve(swimmer, model, method, **options)
    _warn_untrusted(result)
    return _plain(speed_from_velocity_function(result.V, swimmer))
