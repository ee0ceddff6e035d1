"""Harmonic balance (Galerkin) of order ``N`` for Eq. 2.5 (SPEC section 3.2)."""

from __future__ import annotations

import numpy as np

from ..params import Swimmer
from ..physics.moments import sample_coefficients
from .result import Solution

__all__ = ["solve_harmonics", "harmonic_balance_coefficients"]


def _quadrature_samples(order: int) -> int:
    # The convolution needs the coefficient functions' harmonics up to 2N; sample well past
    # that so that their aliasing error stays at rounding even for touching spheres.
    return int(2 ** np.ceil(np.log2(max(128, 8 * order))))


def harmonic_balance_coefficients(friction, mass, drive, omega, order: int):
    """Galerkin solution of ``d/dt (M U) + Z U = I`` with harmonics ``|k| <= order``.

    Parameters
    ----------
    friction, mass, drive : numpy.ndarray
        Samples of ``Z``, ``M``, ``I`` on the uniform phase grid (trailing axis).
    omega : numpy.ndarray
        Angular frequency (broadcasts against the leading axes).
    order : int
        ``N``.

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
    """
    samples = friction.shape[-1]
    cz = np.fft.fft(friction, axis=-1) / samples
    cm = np.fft.fft(mass, axis=-1) / samples
    ci = np.fft.fft(drive, axis=-1) / samples
    k = np.arange(-order, order + 1)
    lag = (k[:, None] - k[None, :]) % samples
    w = np.asarray(omega)[..., None, None]
    matrix = 1j * k[:, None] * cm[..., lag] + cz[..., lag] / w
    rhs = ci[..., k % samples] / w[..., 0]
    # Row equilibration: at large R the mass rows (k != 0) outweigh the friction row k = 0,
    # which alone fixes the small mean u_0; unscaled, pivoting would drown it in rounding.
    scale = 1.0 / np.max(np.abs(matrix), axis=-1)
    return np.linalg.solve(matrix * scale[..., None], (rhs * scale)[..., None])[..., 0]


def solve_harmonics(swimmer: Swimmer, model: str, *, harmonics: int = 8,
                    estimate_error: bool = True) -> Solution:
    """Mean swimming velocity by harmonic balance of order ``N = harmonics``.

    Converges exponentially in ``N``; the paper's "exact" curves used ``N = 6``.  ``N = 1``
    here is *not* the first-harmonic ``V^(1)``: it keeps the second harmonics of ``Z`` and
    ``M`` in the products (SPEC section 3.2).

    Parameters
    ----------
    swimmer : Swimmer
    model : str
    harmonics : int
        Order ``N >= 1``.
    estimate_error : bool
        Also solve at order ``N - 1`` and report ``|V_N - V_{N-1}|`` as ``error_estimate``
        (an upper bound for exponential convergence), floored at the rounding error of the
        mean, which grows like ``sqrt(N omega M_0 / Z_0)`` (large ``R`` and ``xi``).
    """
    order = int(harmonics)
    if order < 1 or order != harmonics:
        raise ValueError(f"harmonics = {harmonics!r} is not allowed; it must be an integer >= 1")
    samples = _quadrature_samples(order)
    friction, mass, drive = sample_coefficients(swimmer, model, samples)
    unit = swimmer.a * swimmer.omega
    u = harmonic_balance_coefficients(friction, mass, drive, swimmer.omega, order)
    coefficients = u[..., order:] / unit[..., None]
    V = coefficients[..., 0].real
    if estimate_error and order > 1:
        lower = harmonic_balance_coefficients(friction, mass, drive, swimmer.omega, order - 1)
        error = np.abs(lower[..., order - 1].real / unit - V)
        # Rounding floor: the mean u_0 is fixed by the friction row alone, against mass rows
        # larger by s ~ N omega M_0/Z_0; where V is far below the oscillation (large R and
        # xi) it is lost to rounding, which truncation cannot show.  Measured against exact
        # (xi = 20, R = 1e2..1e4) the lost part grows like eps |u| sqrt(s).
        stiffness = 1 + order * swimmer.omega * np.abs(mass.mean(-1)) / np.abs(friction.mean(-1))
        amplitude = np.sum(np.abs(coefficients), axis=-1)
        error = np.maximum(error, 4 * np.finfo(float).eps * amplitude * np.sqrt(stiffness))
    else:
        error = np.full(swimmer.shape, np.nan)
    # f = 0 gives a zero right-hand side and so exactly zero coefficients.
    return Solution(
        V=V,
        model=model,
        method="harmonics",
        harmonics=order,
        coefficients=coefficients,
        error_estimate=error,
        swimmer=swimmer,
    )
