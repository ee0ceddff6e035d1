"""Harmonic balance (Galerkin) of order ``N`` for Eq. 2.5."""

from __future__ import annotations

import dataclasses
import math
from typing import ClassVar

import numpy as np

from ..errors import ParameterError
from ..physics.parameters import Swimmer
from ..physics.models import Model
from ..physics.moments import sample_coefficients
from .base import Method, register_method
from .result import Solution, Status

__all__ = ["HarmonicBalance", "harmonic_balance_coefficients"]


def _quadrature_samples(order: int) -> int:
    # The convolution needs the coefficient functions' harmonics up to 2N; sample well past
    # that so that their aliasing error stays at rounding even for touching spheres.
    return int(2 ** np.ceil(np.log2(max(128, 8 * order))))


def harmonic_balance_coefficients(friction, mass, drive, omega, order: int, mean_drive=None):
    """Galerkin solution of ``d/dt (M U) + Z U = I`` with harmonics ``|k| <= order``.

    Parameters
    ----------
    friction, mass, drive : numpy.ndarray
        Samples of ``Z``, ``M``, ``I`` on the uniform phase grid (trailing axis).
    omega : numpy.ndarray
        Angular frequency (broadcasts against the leading axes).
    order : int
        ``N``.
    mean_drive : numpy.ndarray, optional
        The exact mean of ``I`` (replaces the samples' mean, e.g. exactly zero in the
        paper's models).

    Returns
    -------
    numpy.ndarray
        Complex coefficients ``u_k`` of ``U``, ``k = -N..N`` (trailing axis), in the units of
        ``I/Z``.

    Notes
    -----
    In phase ``tau = omega t`` the equation is ``i k (M * U)_k + ((Z/omega) * U)_k =
    I_k/omega`` for each harmonic ``k``, with ``*`` the full Fourier convolution (no
    truncation of the coefficient functions, unlike the first-harmonic approximation).
    The mean impetus ``I_0`` enters the ``k = 0`` row, so a force of non-zero mean is
    handled.
    """
    samples = friction.shape[-1]
    cz = np.fft.fft(friction, axis=-1) / samples
    cm = np.fft.fft(mass, axis=-1) / samples
    ci = np.fft.fft(drive, axis=-1) / samples
    if mean_drive is not None:
        ci[..., 0] = mean_drive
    k = np.arange(-order, order + 1)
    lag = (k[:, None] - k[None, :]) % samples
    w = np.asarray(omega)[..., None, None]
    matrix = 1j * k[:, None] * cm[..., lag] + cz[..., lag] / w
    rhs = ci[..., k % samples] / w[..., 0]
    # Row equilibration: at large R the mass rows (k != 0) outweigh the friction row k = 0,
    # which alone fixes the small mean u_0; unscaled, pivoting would drown it in rounding.
    scale = 1.0 / np.max(np.abs(matrix), axis=-1)
    return np.linalg.solve(matrix * scale[..., None], (rhs * scale)[..., None])[..., 0]


#: The highest order: the work grows like N^3 and the memory like N^2 per point.
MAX_ORDER = 256


@register_method
@dataclasses.dataclass(frozen=True)
class HarmonicBalance(Method):
    """Harmonic balance of order ``N``: ``U = sum_{|k| <= N} u_k e^{ik omega t}`` with the full
    Fourier convolution of ``M`` and ``Z`` with ``U``.

    Converges exponentially in ``N``; the paper's "exact" curves used ``N = 6``.  ``N = 1``
    here is *not* the first-harmonic ``V^(1)``: it keeps the second harmonics of ``Z`` and
    ``M`` in the products (``V^(1)`` truncates the coefficient functions too).

    Parameters
    ----------
    harmonics : int
        Order ``N >= 1``.
    rtol : float
        Tolerance: a point is flagged ``NOT_CONVERGED`` where its error estimate, the
        rounding floor below included, exceeds ``rtol |V|`` (the definition every method
        shares: a value good only to rounding of a large oscillation is not good to
        ``rtol``).
    estimate_error : bool
        Estimate the truncation error as ``|V_N - V_{N-1}|`` (the error of ``V_{N-1}``, an
        upper bound for ``V_N`` under exponential convergence; for ``N = 1``:
        ``2 |V_2 - V_1|``, a bound while ``V_N`` converges by a factor ``q < 1/2`` per
        order, as it does by far: ``q ~ 0.01`` at Sec. VII's first case), floored at this
        method's rounding error of the mean, ``4 eps sum|u_k| sqrt(s)`` with
        ``s = 1 + N omega M_0/Z_0`` (large ``R`` and ``xi``: the stiff mass rows of the
        linear solve; ``|V|`` below it is flagged ``ROUNDING_FLOOR``).  Where ``s`` is
        large that floor exceeds ``8 eps max|U|``: a real rounding loss of the method
        (flagged ``NOT_CONVERGED`` where it exceeds ``rtol |V|``) (e.g. ``xi = 20,
        R = 10^4``: 3e-6 off exact at ``N = 8``, 4e-4 at ``R = 10^6``).

    References
    ----------
    .. [1] B. U. Felderhof, "Optimizing the mean swimming velocity of a model two-sphere
       swimmer", arXiv:2206.05272 (2022), Sec. III and Sec. VII ("up to order six").
    """

    name: ClassVar[str] = "harmonics"
    blas: ClassVar[bool] = True  # batched linear solves
    max_chunk_points: ClassVar[int] = 65536
    memory_option: ClassVar[str] = "harmonics"
    harmonics: int = 8
    rtol: float = 1e-6
    estimate_error: bool = True

    def bytes_per_point(self) -> int:
        """The ``(2N+1)``-square complex system, its gathered parts, the scaled copy and
        LAPACK's (measured 3.1-3.5 times one matrix): ``64 (2N+1)^2``, plus ``48 samples``
        for the ``max(128, 8N)`` coefficient samples.  ``N = 8``: 24 KiB; ``N = 2000``:
        1.0 GB."""
        samples = 2 ** math.ceil(math.log2(max(128, 8 * self.harmonics)))
        return 64 * (2 * self.harmonics + 1) ** 2 + 48 * samples

    def __post_init__(self) -> None:
        order = self.harmonics
        if isinstance(order, bool) or not isinstance(order, (int, np.integer)) or order < 1:
            raise ParameterError(f"harmonics = {order!r} is not allowed; it must be an "
                                 "integer >= 1")
        if order > MAX_ORDER:
            raise ParameterError(f"harmonics = {order} is not allowed; it must be <= {MAX_ORDER} "
                                 "(the work grows like N^3 per point)")
        _check_rtol(self.rtol)

    def solve(self, swimmer: Swimmer, model: Model) -> Solution:
        order = int(self.harmonics)
        other = order - 1 if order > 1 else 2  # the order of the error estimate
        samples = _quadrature_samples(max(order, other))
        exact_mean = model.mean_impetus(swimmer)
        friction, mass, drive = sample_coefficients(swimmer, model, samples, exact_mean)
        mean_drive = None if exact_mean is None else np.broadcast_to(exact_mean, swimmer.shape)
        unit = swimmer.a * swimmer.omega
        u = harmonic_balance_coefficients(friction, mass, drive, swimmer.omega, order, mean_drive)
        coefficients = u[..., order:] / unit[..., None]
        V = coefficients[..., 0].real + 0.0  # + 0.0: no -0 in a table
        status = np.zeros(swimmer.shape, dtype=np.int64)
        massless = np.all(swimmer.omega[..., None] * mass <= np.finfo(float).eps * friction,
                          axis=-1)
        status[massless] |= int(Status.NO_INERTIA)
        if self.estimate_error:
            neighbour = harmonic_balance_coefficients(friction, mass, drive, swimmer.omega,
                                                      other, mean_drive)
            error = np.abs(neighbour[..., other].real / unit - V)
            if other > order:  # N = 1 against N = 2: |V_2 - V_1| (1 + q) <= 2 |V_2 - V_1|
                error = 2 * error
            # Rounding floor: the mean u_0 is fixed by the friction row alone, against mass
            # rows larger by s ~ N omega M_0/Z_0; where V is far below the oscillation (large
            # R and xi) it is lost to rounding, which truncation cannot show.  Measured
            # against exact (xi = 20, R = 1e2..1e4) the lost part grows like eps |u| sqrt(s).
            stiffness = 1 + order * swimmer.omega * np.abs(mass.mean(-1)) / np.abs(friction.mean(-1))
            amplitude = np.sum(np.abs(coefficients), axis=-1)
            floor = 4 * np.finfo(float).eps * amplitude * np.sqrt(stiffness)
            error = np.maximum(error, floor)
            status[np.abs(V) < floor] |= int(Status.ROUNDING_FLOOR)
            # NOT_CONVERGED as in every method: the estimate, rounding floor included,
            # exceeds rtol |V| (a value good only to the floor is not good to rtol either)
            limit = self.rtol * np.abs(V)
            status[error > limit] |= int(Status.NOT_CONVERGED)
        else:
            error = np.full(swimmer.shape, np.nan)
        # f = 0 gives a zero right-hand side and so exactly zero coefficients.
        return Solution(
            V=V,
            model=model,
            method=self.name,
            harmonics=order,
            coefficients=coefficients,
            error_estimate=error,
            status=status,
            swimmer=swimmer,
            options=self.options(),
        )


def _check_rtol(rtol) -> None:
    if isinstance(rtol, bool) or not isinstance(rtol, (int, float, np.floating)) \
            or not 0 < rtol < 1:
        raise ParameterError(f"rtol = {rtol!r} is not allowed; it must be a number in (0, 1)")
