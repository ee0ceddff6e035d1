"""The exact periodic solution of Eq. 2.5 by an integrating factor, evaluated spectrally.

With ``P = M U`` and phase ``tau = omega t``, Eq. 2.5 reads ``P' + g P = F`` with
``g = Z/(omega M) > 0`` and ``F = I/omega``.  Its periodic solution is

    P(tau) = exp(-phi(tau)) int_{-inf}^{tau} exp(phi(s)) F(s) ds,     phi' = g.

Written with ``exp(phi)`` directly this overflows or loses all digits when ``g`` is large
(small ``R``: ``phi`` varies by ``~1/R`` over a period).  The time change

    theta(tau) = phi(tau) / g_0 = tau + phi~(tau) / g_0,    g_0 = mean(g),

turns the equation into one with the constant rate ``g_0``:
``dP/dtheta + g_0 P = g_0 F / g``.  In ``theta``-harmonics its periodic solution is simply
``P_k = J_k / (g_0 + i k)`` with

    J_k = (1/2pi) int J(theta) e^{-ik theta} dtheta = mean over tau of F(tau) e^{-ik theta(tau)},

an integral of an analytic periodic function, exact to rounding by the trapezoidal rule.
No exponential of ``phi`` is ever formed, so the method is stable for every ``R``.
``J_0 = mean(F)`` is the model's mean impetus (zero in the paper's models, where
``I = d(G_m + G_f)/dt``, Eqs. 2.12, 2.15); ``P_0 = J_0 / g_0`` carries a force of non-zero
mean.

The resolution is chosen per point from ``rtol`` (:class:`ExactPeriodic`): ``n`` phase
samples and ``K = n/2 - 1`` modes, ``n = 32, 64, 128, ...``, doubled until the truncation
estimate ``|V(K) - V(K/2)|`` is below ``rtol |V|``.
"""

from __future__ import annotations

import dataclasses
from typing import ClassVar

import numpy as np

from ..errors import ParameterError
from ..physics.parameters import Swimmer
from ..physics.models import Model
from ..physics.moments import fourier_coefficients, phase_grid
from .base import Method, register_method
from .harmonic_balance import _check_rtol
from .result import Solution, Status, rounding_floor

__all__ = ["ExactPeriodic", "periodic_velocity", "COARSEST_SAMPLES"]

#: Phase samples of the first level; each further level doubles them.
COARSEST_SAMPLES = 32
#: Points per chunk: bounds the ``points x samples x modes`` work of one level (the
#: largest chunk of chunked evaluation, ``chunks.MAX_CHUNK_POINTS``; 256 ran at 0.7x the
#: points/s, the numpy calls on short arrays).
CHUNK = 1024
#: Bytes of the powers ``e^{ik theta_j}`` of one block of points (some 256 points at 64
#: samples: long numpy calls; more gains nothing).
POWER_BYTES = 8 * 2**20
_POWER_STEP = 8


def modes_for(samples: int) -> int:
    """``theta``-harmonics ``K = n/2 - 1`` kept at ``n`` samples (below the Nyquist mode)."""
    return samples // 2 - 1


def periodic_velocity(friction, mass, drive, omega, modes: int, mean_drive=None):
    """Samples of the periodic ``U(tau)`` on the phase grid.

    Parameters
    ----------
    friction, mass, drive : numpy.ndarray
        ``Z``, ``M``, ``I`` on the uniform phase grid (trailing axis, ``n`` samples),
        leading axis the points.
    omega : numpy.ndarray
        One per point.
    modes : int
        Number ``K`` of ``theta``-harmonics kept in ``P``; ``K < n/2``.
    mean_drive : numpy.ndarray, optional
        The exact mean of ``I`` per point (else the samples' mean is used).

    Returns
    -------
    U : numpy.ndarray
        ``U = P/M`` on the grid.
    V_half : numpy.ndarray
        The mean of ``U`` with only ``K/2`` modes (for the truncation estimate).
    massless : numpy.ndarray of bool
        Points without inertia (``omega M <= eps Z`` everywhere), solved as ``U = I/Z``.
    """
    samples = friction.shape[-1]
    w = np.asarray(omega)[..., None]
    # No inertia (or so little that omega M/Z is below rounding, where Z/(omega M) would
    # overflow): U = I/Z is the periodic solution to double precision.  omega M <= eps Z
    # is Z/(omega M) >= 1/eps (inf where M = 0): read off the rate, which is needed anyway.
    rate = friction / (w * mass)
    massless = np.all(rate >= 1 / np.finfo(float).eps, axis=-1, keepdims=True)
    any_massless = massless.any()
    if any_massless:
        mass = np.where(massless, 1.0, mass)
        rate = np.where(massless, friction, rate)  # any finite rate: these rows are replaced
    force = drive / w
    rate_coefficients = fourier_coefficients(rate)
    g0 = rate_coefficients[..., :1].real
    # phi~ = antiderivative of g - g0 (zero mean), its samples from the coefficients
    # c_k / (ik) times n (irfft divides by n); theta = tau + phi~/g0.
    phi_tilde = np.fft.irfft(rate_coefficients * _antiderivative(samples), n=samples, axis=-1)
    theta = phase_grid(samples) + phi_tilde / g0
    # e^{i theta} from the real cosine and sine (numpy's SIMD loops; a complex exp is ~2x slower)
    base = np.empty(theta.shape, dtype=complex)
    np.cos(theta, out=base.real)
    np.sin(theta, out=base.imag)
    # P_k = J_k / (g0 + ik) with J_k = mean_j F_j e^{-ik theta_j}, k = 1..K; P_0 = J_0 / g0.
    # The weights carry the 2 of P = P_0 + 2 Re sum_k P_k e^{ik theta}.
    weights = 2 / (samples * (g0 + 1j * np.arange(1, modes + 1)))
    mean_force = (np.mean(force, axis=-1, keepdims=True) if mean_drive is None
                  else np.asarray(mean_drive)[..., None] / w)
    points = base.shape[0]
    complex_force = force.astype(complex)
    P = np.empty(base.shape)
    P_half = np.empty(base.shape)
    half = modes // 2
    # The powers e^{ik theta_j} of a block of points are stored mode-major (K x points x n):
    # each power is then one contiguous product over the whole block (point-major, the rows
    # of one mode lie a power-of-two stride apart and thrash the cache: 3x slower), and
    # the blocks are as large as POWER_BYTES allows (fewer, longer numpy calls).  The two
    # transforms are batched matrix products (BLAS) on strided views, one matrix a point.
    padded = _padded(modes)
    block = int(max(1, min(points, POWER_BYTES // (16 * padded * samples))))
    work = np.empty((padded, block, samples), dtype=complex)
    for start in range(0, points, block):
        part = slice(start, start + block)
        z = base[part]
        count = z.shape[0]
        # (points, K, n) views of the mode-major powers e^{ik theta_j}
        powers = np.moveaxis(_powers(z, modes, work[:, :count]), 0, 1)
        # F is real, so conj(sum_j F_j e^{ik theta_j}) = sum_j F_j e^{-ik theta_j}.
        J = np.matmul(powers, complex_force[part, :, None])[..., 0].conj()
        Pk = (J * weights[part])[:, None, :]
        low = np.matmul(Pk[..., :half], powers[:, :half]).real[:, 0]
        P_half[part] = low
        np.add(low, np.matmul(Pk[..., half:], powers[:, half:]).real[:, 0], out=P[part])
    steady = mean_force / g0
    inverse_mass = 1 / mass
    P += steady
    P_half += steady
    U = P * inverse_mass
    V_half = np.mean(P_half * inverse_mass, axis=-1)
    if any_massless:  # U = I/Z without inertia
        rows = massless[..., 0]
        U[rows] = drive[rows] / friction[rows]
        V_half[rows] = U[rows].mean(-1)
    return U, V_half, massless[..., 0]


def _antiderivative(samples: int) -> np.ndarray:
    """``n / (ik)`` for ``k = 0..n/2`` (0 at ``k = 0``): the coefficients of the zero-mean
    antiderivative, for ``irfft`` (which divides by ``n``)."""
    k = np.arange(samples // 2 + 1)
    out = np.zeros(k.size, dtype=complex)
    out[1:] = samples / (1j * k[1:])
    return out


def _padded(count: int) -> int:
    return -(-count // _POWER_STEP) * _POWER_STEP


def _powers(base, count: int, out):
    """``base**k`` for ``k = 1..count`` into ``out[k - 1]`` (``base``: points x n, ``out``:
    modes x points x n).

    Sequential products within blocks of ``B = 8`` and across blocks (``base^(B m + r) =
    (base^B)^m base^r``), so the rounding error grows like ``B + K/B`` products, not ``K``.
    """
    block = _POWER_STEP
    out[0] = base
    for r in range(1, block):
        np.multiply(out[r - 1], base, out=out[r])
    small = out[:block]
    step = out[block - 1].copy()
    anchor = step.copy()
    for m in range(1, out.shape[0] // block):
        np.multiply(anchor, small, out=out[m * block:(m + 1) * block])
        anchor *= step
    return out[:count]


@register_method
@dataclasses.dataclass(frozen=True)
class ExactPeriodic(Method):
    """The exact periodic solution of Eq. 2.5 (the paper's "exact" value), to ``rtol``.

    Parameters
    ----------
    rtol : float
        Relative accuracy asked of ``V``.  Each point starts with ``n = 32`` phase samples
        and ``K = n/2 - 1`` modes; where the truncation estimate ``|V(K) - V(K/2)|`` exceeds
        ``rtol |V|`` (and the rounding floor) ``n`` and ``K`` are doubled (or quadrupled
        where doubling is predicted to fall short), up to ``max_samples``.  Easy points stop
        early.
    max_samples : int
        Largest number of phase samples (a power of two from 32 to 4096); a point whose
        estimate still exceeds ``rtol |V|`` and the rounding floor there is flagged
        ``NOT_CONVERGED``.

    Notes
    -----
    ``error_estimate`` is ``|V(K) - V(K/2)|`` at the finest level used (the contribution of
    the upper half of the modes: for exponential convergence a bound on the error of
    ``V(K/2)``, so conservative for ``V(K)``; aliasing at too few samples pollutes the high
    modes more than the low ones, so it shows there too), never below the rounding floor
    ``8 eps max|U|`` of a mean computed from an oscillation of that amplitude (where most
    estimates end: the truncation error falls below it).  Against a fixed 1024-sample
    solution on 400 random swimmers (touching included) the difference stayed below the
    estimate, at a median 1/80 and at most 0.06 of it (tests/test_solvers.py checks that
    the estimate alone bounds the error, against that reference and harmonic balance of
    order 40).  ``|V|`` below the floor is flagged ``ROUNDING_FLOOR`` (at ``R -> 0`` the
    mean is a tiny residue of the oscillation).  ``NOT_CONVERGED`` is set, as by every
    method, where the estimate exceeds ``rtol |V|``: where ``max_samples`` was reached
    first, and where the estimate sits at the rounding floor above ``rtol |V|`` (``V`` far
    below its oscillation, at large or small ``R``: ``xi = 0.5, delta = 3.5, eps = 2``,
    ``R = 2e13`` has a floor at half of ``|V|``).  Refinement stops at the floor (it cannot
    improve on rounding), but the value is not called good to ``rtol``.
    ``coefficients`` are the ``tau``-harmonics of ``U`` from its samples, zero-padded to the
    finest level used.  The result of a point does not depend on the other points solved
    with it.

    References
    ----------
    .. [1] B. U. Felderhof, "Optimizing the mean swimming velocity of a model two-sphere
       swimmer", arXiv:2206.05272 (2022), Sec. VII ("exact" curves, Ref. 2 there).
    """

    name: ClassVar[str] = "exact"
    blas: ClassVar[bool] = True  # batched matrix products
    max_chunk_points: ClassVar[int] = 1024
    memory_option: ClassVar[str] = "max_samples"
    rtol: float = 1e-10
    max_samples: int = 512

    def bytes_per_point(self) -> int:
        """At most ``max_samples`` values of ``Z, M, I, U`` and their transforms (each
        point is refined up to it): ``64 max_samples``, 32 KiB at the default (measured
        7.5 KiB a point for 1024 random swimmers, touching ones among them)."""
        return 64 * self.max_samples

    def __post_init__(self) -> None:
        _check_rtol(self.rtol)
        n = self.max_samples
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < COARSEST_SAMPLES \
                or n & (n - 1) or n > 4096:
            raise ParameterError(f"max_samples = {n!r} is not allowed; it must be a power of "
                                 f"two from {COARSEST_SAMPLES} to 4096")

    def solve(self, swimmer: Swimmer, model: Model) -> Solution:
        flat = swimmer.flat()
        size = flat.a.size
        results = [self._solve_chunk(flat[start:start + CHUNK], model)
                   for start in range(0, size, CHUNK)]
        width = max((r[0].shape[-1] for r in results), default=COARSEST_SAMPLES // 2 + 1)
        coefficients = np.zeros((size, width), dtype=complex)
        V, error, status = (np.empty(size), np.empty(size), np.empty(size, dtype=np.int64))
        for start, (c, v, e, s) in zip(range(0, size, CHUNK), results):
            where = slice(start, start + v.size)
            coefficients[where, :c.shape[-1]] = c
            V[where], error[where], status[where] = v, e, s
        shape = swimmer.shape
        unit = (swimmer.a * swimmer.omega).reshape(-1)
        return Solution(
            V=(V / unit).reshape(shape) + 0.0,  # + 0.0: no -0 in a table
            model=model,
            method=self.name,
            harmonics=None,
            coefficients=(coefficients / unit[:, None]).reshape(shape + (width,)),
            error_estimate=(error / unit).reshape(shape),
            status=status.reshape(shape),
            swimmer=swimmer,
            options=self.options(),
        )

    def _solve_chunk(self, part: Swimmer, model: Model):
        """Coefficients, ``V``, error and status (dimensional) of up to :data:`CHUNK` points.

        Points not converged at ``n`` samples go to ``2n``, or straight to ``4n`` where even
        ``2n`` is predicted to fall short: under exponential convergence the estimate at
        ``2n`` is about ``|U| (e_n/|U|)^2`` (twice the modes), ``e_n`` the one at ``n``.
        """
        count = part.a.size
        exact_mean = model.mean_impetus(part)
        mean_drive = None if exact_mean is None else np.broadcast_to(exact_mean, (count,))
        V, change, floor = np.empty(count), np.empty(count), np.empty(count)
        massless = np.zeros(count, dtype=bool)
        level = np.full(count, COARSEST_SAMPLES)
        spectra = []  # (samples, rows, U samples)
        # the mean impetus once per chunk (the extension's streaming is its costly part)
        given = {} if mean_drive is None else {"mean_impetus": mean_drive[:, None]}
        start = tuple(np.ascontiguousarray(c) for c in np.broadcast_arrays(
            *model.coefficients(phase_grid(COARSEST_SAMPLES), part.expand(), **given)))
        pending = [(COARSEST_SAMPLES, 1, np.arange(count), start)]
        while pending:
            later = []
            for samples, factor, rows, grids in pending:
                sub = part[rows]
                if factor > 1:  # refine: the previous level's samples are every factor-th one
                    fresh = np.arange(samples) % factor != 0
                    given = {} if mean_drive is None else {
                        "mean_impetus": mean_drive[rows, None]}
                    new = model.coefficients(phase_grid(samples)[fresh], sub.expand(), **given)
                    refined = []
                    for old, extra in zip(grids, np.broadcast_arrays(*new)):
                        grid = np.empty((rows.size, samples))
                        grid[:, ::factor] = old
                        grid[:, fresh] = extra
                        refined.append(grid)
                    grids = tuple(refined)
                drive_mean = None if mean_drive is None else mean_drive[rows]
                # the samples' own error: every other sample, half the modes (a quarter of
                # the work).  Both V(K) and V(K/2) see the same n samples, so their change
                # misses the aliasing of coefficients too sharp for n (near contact at large
                # R the extension model's V was 8e-10 off with an estimate of 6e-11).  After
                # a doubling that is the previous level's V, computed from the same samples
                # with the same modes: taken, not computed again.
                if factor == 2:
                    coarse = V[rows]
                else:
                    coarse = periodic_velocity(*(g[:, ::2] for g in grids), sub.omega,
                                               modes_for(samples // 2), drive_mean)[0].mean(-1)
                U, V_half, massless[rows] = periodic_velocity(
                    *grids, sub.omega, modes_for(samples), drive_mean)
                V[rows] = U.mean(-1)
                change[rows] = np.maximum(np.abs(V[rows] - V_half), np.abs(V[rows] - coarse))
                amplitude = np.max(np.abs(U), axis=-1)
                floor[rows] = rounding_floor(amplitude)
                level[rows] = samples
                spectra.append((samples, rows, U))
                open_ = ~_converged(V[rows], change[rows], floor[rows], self.rtol)
                if samples >= self.max_samples or not open_.any():
                    continue
                with np.errstate(divide="ignore", invalid="ignore"):
                    predicted = amplitude * (change[rows] / amplitude) ** 2
                short = predicted > np.maximum(self.rtol * np.abs(V[rows]), floor[rows])
                for jump in (False, True):
                    chosen = open_ & (short == jump)
                    target = min(samples * (4 if jump else 2), self.max_samples)
                    if chosen.any():
                        later.append((target, target // samples, rows[chosen],
                                      tuple(g[chosen] for g in grids)))
            pending = later
        finest = max(n for n, _, _ in spectra)
        coefficients = np.zeros((count, finest // 2 + 1), dtype=complex)
        for n, rows, values in spectra:
            chosen = level[rows] == n
            coefficients[rows[chosen], :n // 2 + 1] = fourier_coefficients(values[chosen])
        error = np.maximum(change, floor)
        status = np.zeros(count, dtype=np.int64)
        # the tolerance is rtol |V|, whatever limits the estimate: an estimate at the
        # rounding floor above rtol |V| is as far from rtol as a truncation error would be
        status[error > self.rtol * np.abs(V)] |= int(Status.NOT_CONVERGED)
        status[np.abs(V) < floor] |= int(Status.ROUNDING_FLOOR)
        status[massless] |= int(Status.NO_INERTIA)
        return coefficients, V, error, status


def _converged(V, change, floor, rtol):
    """Two levels agree to ``rtol |V|`` or to rounding; a non-finite value cannot improve."""
    return (change <= rtol * np.abs(V)) | (change <= floor) | ~np.isfinite(V)
