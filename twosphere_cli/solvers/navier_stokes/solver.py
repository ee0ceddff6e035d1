"""The small-amplitude Navier-Stokes solver: ``v2(R)`` of one swimmer on two mesh levels.

:func:`solve_small_amplitude` is the API: for a swimmer ``(xi, delta, sigma_a, sigma_b)``
and an array of ``R`` it returns ``v2 = V/eps^2`` on the requested mesh level, the same on
a level 1.5 times coarser, a grid-convergence error estimate from the two, and a
:class:`~twosphere_cli.solvers.Status` per point.  The physics and the method are in
:mod:`.small_amplitude`; docs/navier-stokes.md gives the measured accuracy and timing.
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np

from ...threads import single_blas_thread
from ..result import Status
from .mesh import MESH_LEVELS, MeshSpec, pair_mesh, surface_sizes
from .small_amplitude import first_order_response, mean_velocity
from .stokes import discretize

__all__ = ["NavierStokesSolution", "solve_small_amplitude", "RTOL", "R_VALIDATED",
           "COARSENING", "ORDER", "SAFETY", "error_estimate", "solution_from_levels"]

#: A point is flagged ``NOT_CONVERGED`` when its error estimate exceeds ``RTOL |v2|``.
RTOL = 0.05
#: The range of ``R`` the solver was checked over (against the shipped Derr et al. series
#: and its own finer meshes); outside it a point carries ``OUTSIDE_MODEL_RANGE``.
R_VALIDATED = (1e-3, 500.0)
#: The error-estimate level is the requested one with every size times this factor.
COARSENING = 1.5
#: The order of convergence the estimate assumes: the lowest measured over the
#: checked points (three levels, sizes 1.5, 1 and 0.5 times the default's;
#: docs/navier-stokes.md, benchmarks/navier_stokes_reference.py), which is also the
#: energy-norm order of P2-P1 elements.
ORDER = 2.0
#: Roache's safety factor of a two-level grid-convergence index (GCI): 3 when only two
#: levels are computed (P. J. Roache, J. Fluids Eng. 116, 405 (1994)).
SAFETY = 3.0


def error_estimate(v2, v2_coarse):
    """The grid-convergence index of ``v2``: ``SAFETY |v2 - v2_coarse| / (COARSENING**ORDER
    - 1)`` (Roache 1994), i.e. 2.4 times the two-level difference: the Richardson estimate
    of ``v2``'s own discretization error for order :data:`ORDER`, times the safety factor
    of a two-level study."""
    return SAFETY * np.abs(np.asarray(v2) - np.asarray(v2_coarse)) / (COARSENING**ORDER - 1.0)


@dataclasses.dataclass(frozen=True)
class NavierStokesSolution:
    """``v2(R)`` of one swimmer from :func:`solve_small_amplitude`.

    Attributes
    ----------
    xi, delta, sigma_a, sigma_b : float
        The swimmer (``xi = b/a``, ``delta = d/a``, densities over the fluid's).
    R : ndarray
        ``a^2 omega rho / eta``.
    v2 : ndarray
        ``V/eps^2`` on the requested mesh level, Felderhof's sign (positive: moving with
        sphere 2, radius ``b``, in front).
    v2_coarse : ndarray
        The same on the level :data:`COARSENING` times coarser.
    error_estimate : ndarray
        :func:`error_estimate`: ``2.4 |v2 - v2_coarse|``, the grid-convergence index of
        ``v2`` (its measured distance to the converged ``reference`` level was below it at
        every point checked; docs/navier-stokes.md).
    status : ndarray of int64
        :class:`~twosphere_cli.solvers.Status` flags: ``NOT_CONVERGED`` where
        ``error_estimate > RTOL |v2|``, ``OUTSIDE_MODEL_RANGE`` outside
        :data:`R_VALIDATED`, ``NON_FINITE_OUTPUT``.
    seconds : ndarray
        Wall time per point (both levels).
    mesh : str or MeshSpec
        The requested level.
    """

    xi: float
    delta: float
    sigma_a: float
    sigma_b: float
    R: np.ndarray
    v2: np.ndarray
    v2_coarse: np.ndarray
    error_estimate: np.ndarray
    status: np.ndarray
    seconds: np.ndarray
    mesh: object

    @property
    def notes(self) -> np.ndarray:
        """The text of each point's status (``""`` where it is ``OK``)."""
        notes = np.full(self.R.shape, "", dtype=object)
        for i, (status, estimate, R) in enumerate(zip(self.status, self.error_estimate,
                                                      self.R)):
            parts = []
            if status & Status.NOT_CONVERGED:
                parts.append(f"not converged: mesh error estimate {estimate:.2g} above "
                             f"{RTOL:g} |v2|")
            if status & Status.OUTSIDE_MODEL_RANGE:
                parts.append(f"R = {R:g} outside the range the Navier-Stokes solver was "
                             f"checked over ({R_VALIDATED[0]:g} <= R <= {R_VALIDATED[1]:g})")
            if status & Status.NON_FINITE_OUTPUT:
                parts.append("not finite: the linear solve failed")
            notes[i] = "; ".join(parts)
        return notes


def _spec(mesh) -> MeshSpec:
    if isinstance(mesh, MeshSpec):
        return mesh
    try:
        return MESH_LEVELS[mesh]
    except KeyError:
        raise ValueError(f"mesh must be one of {sorted(MESH_LEVELS)} or a MeshSpec, "
                         f"not {mesh!r}") from None


class _Level:
    """One mesh level of one swimmer: the discretization and the rigid-pair flow, reused
    for every ``R`` whose Stokes layer asks for the same surface sizes."""

    def __init__(self, xi, delta, spec):
        self.xi, self.delta, self.spec = xi, delta, spec
        self._cache = {}

    def v2(self, R, sigma_a, sigma_b) -> float:
        # one BLAS thread, as the other kernels (twosphere_cli.threads): beside a busy core a
        # multi-threaded BLAS spins in assembly and factorization (a reference point took
        # 40.7 s against 19.3 s), and on an idle machine it gained nothing
        with single_blas_thread():
            key = surface_sizes(self.spec, self.xi, R)
            if key not in self._cache:
                self._cache.clear()            # one mesh at a time: R is visited in order
                disc = discretize(pair_mesh(self.xi, self.delta, R, self.spec))
                self._cache[key] = (disc, disc.solve(0.0, [[1.0, 1.0]]))
            disc, hat = self._cache[key]
            return mean_velocity(disc, first_order_response(disc, R, sigma_a, sigma_b), hat)


def solve_small_amplitude(xi, delta, sigma_a=1.0, sigma_b=1.0, R=(1.0,), *,
                          mesh="default") -> NavierStokesSolution:
    """Small-amplitude Navier-Stokes ``v2 = V/eps^2`` of a two-sphere swimmer at each ``R``.

    Parameters
    ----------
    xi, delta, sigma_a, sigma_b : float
        ``b/a``, ``d/a`` (``> 1 + xi``), ``rho_a/rho``, ``rho_b/rho``.
    R : array_like
        ``a^2 omega rho / eta`` (``>= 0``), any order.
    mesh : {"default", "fine", "coarse"} or MeshSpec
        The level reported in ``v2``; the error estimate uses it coarsened by
        :data:`COARSENING`.

    Returns
    -------
    NavierStokesSolution

    Raises
    ------
    ValueError
        Overlapping spheres, a negative or non-finite ``R``, non-positive radii or
        densities, an unknown mesh level.

    Notes
    -----
    The ``eps -> 0`` limit of Felderhof's swimmer (arXiv:2206.05272, Eq. 1.1: the gap
    ``d + f sin(omega t)`` is prescribed, the spheres move freely) with the full
    Navier-Stokes equations, as Derr et al., J. Fluid Mech. 952, A8 (2022); the method is
    described in :mod:`twosphere_cli.solvers.navier_stokes.small_amplitude`.  Serial, one core.
    """
    xi, delta, sigma_a, sigma_b = (float(v) for v in (xi, delta, sigma_a, sigma_b))
    R = np.atleast_1d(np.asarray(R, dtype=float)).ravel()
    if not (xi > 0 and sigma_a > 0 and sigma_b > 0):
        raise ValueError("xi, sigma_a and sigma_b must be positive")
    if not delta > 1.0 + xi:
        raise ValueError(f"the spheres overlap: delta = {delta:g} must exceed 1 + xi = "
                         f"{1 + xi:g}")
    if not np.all(np.isfinite(R) & (R >= 0)):
        raise ValueError("R must be finite and >= 0")
    spec = _spec(mesh)
    levels = [_Level(xi, delta, spec), _Level(xi, delta, spec.coarser(COARSENING))]
    values = np.full((2, R.size), np.nan)
    seconds = np.zeros(R.size)
    for i in np.argsort(R):
        start = time.perf_counter()
        for level, row in zip(levels, values):
            row[i] = level.v2(R[i], sigma_a, sigma_b)
        seconds[i] = time.perf_counter() - start
    return solution_from_levels(xi, delta, sigma_a, sigma_b, R, *values, mesh=mesh,
                                seconds=seconds)


def solution_from_levels(xi, delta, sigma_a, sigma_b, R, v2, v2_coarse, *, mesh="default",
                         seconds=None) -> NavierStokesSolution:
    """The :class:`NavierStokesSolution` of ``v2`` on the requested level and on the level
    :data:`COARSENING` times coarser (solved, or read back from a cache of such values):
    the error estimate (:func:`error_estimate`) and the status of each point."""
    R, v2, v2_coarse = (np.atleast_1d(np.asarray(v, dtype=float)) for v in (R, v2, v2_coarse))
    estimate = error_estimate(v2, v2_coarse)
    status = np.zeros(R.size, dtype=np.int64)
    status[~(estimate <= RTOL * np.abs(v2))] |= int(Status.NOT_CONVERGED)
    status[(R < R_VALIDATED[0]) | (R > R_VALIDATED[1])] |= int(Status.OUTSIDE_MODEL_RANGE)
    status[~np.isfinite(v2)] |= int(Status.NON_FINITE_OUTPUT)
    return NavierStokesSolution(xi=float(xi), delta=float(delta), sigma_a=float(sigma_a),
                                sigma_b=float(sigma_b), R=R, v2=v2, v2_coarse=v2_coarse,
                                error_estimate=estimate, status=status,
                                seconds=np.full(R.size, np.nan) if seconds is None
                                else seconds, mesh=mesh)
