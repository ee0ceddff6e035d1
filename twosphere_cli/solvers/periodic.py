"""The exact periodic solution of Eq. 2.5 by an integrating factor, evaluated spectrally.

With ``P = M U`` and phase ``tau = omega t``, Eq. 2.5 reads ``P' + g P = F`` with
``g = Z/(omega M) > 0`` and ``F = I/omega``.  Its periodic solution is

    P(tau) = exp(-phi(tau)) int_{-inf}^{tau} exp(phi(s)) F(s) ds,     phi' = g

(SPEC section 3.3).  Written with ``exp(phi)`` directly this overflows or loses all digits
when ``g`` is large (small ``R``: ``phi`` varies by ``~1/R`` over a period).  The time change

    theta(tau) = phi(tau) / g_0 = tau + phi~(tau) / g_0,    g_0 = mean(g),

turns the equation into one with the constant rate ``g_0``:
``dP/dtheta + g_0 P = g_0 F / g``.  In ``theta``-harmonics its periodic solution is simply
``P_k = J_k / (g_0 + i k)`` with

    J_k = (1/2pi) int J(theta) e^{-ik theta} dtheta = mean over tau of F(tau) e^{-ik theta(tau)},

an integral of an analytic periodic function, exact to rounding by the trapezoidal rule.
No exponential of ``phi`` is ever formed, so the method is stable for every ``R``.
``J_0 = mean(F) = 0`` exactly, because ``I = d(G_m + G_f)/dt`` (Eqs. 2.11, 2.14).
"""

from __future__ import annotations

import numpy as np

from ..params import Swimmer
from ..physics.moments import fourier_coefficients, sample_coefficients
from .result import Solution

__all__ = ["solve_exact", "periodic_velocity"]


def periodic_velocity(friction, mass, drive, omega, modes: int):
    """Samples of the periodic ``U(tau)`` on the phase grid, and a truncation estimate.

    Parameters
    ----------
    friction, mass, drive : numpy.ndarray
        ``Z``, ``M``, ``I`` on the uniform phase grid (trailing axis, ``n`` samples).
    omega : numpy.ndarray
    modes : int
        Number ``K`` of ``theta``-harmonics kept in ``P``; ``K < n/2``.

    Returns
    -------
    U : numpy.ndarray
        ``U = P/M`` on the grid.
    U_coarse : numpy.ndarray
        The same with ``K/2`` harmonics (for the error estimate).
    """
    samples = friction.shape[-1]
    w = np.asarray(omega)[..., None]
    # No inertia (or so little that omega M/Z is below rounding, where Z/(omega M) would
    # overflow): U = I/Z is the periodic solution to double precision.
    massless = np.all(w * mass <= np.finfo(float).eps * friction, axis=-1, keepdims=True)
    mass_safe = np.where(massless, 1.0, mass)
    rate = friction / (w * mass_safe)
    force = drive / w
    rate_coefficients = fourier_coefficients(rate)
    g0 = rate_coefficients[..., :1].real
    k = np.arange(rate_coefficients.shape[-1])
    # phi~ = antiderivative of g - g0 (zero mean); theta = tau + phi~/g0.
    phi_coefficients = np.where(k > 0, rate_coefficients / np.where(k > 0, 1j * k, 1), 0)
    phi_tilde = np.fft.irfft(phi_coefficients * samples, n=samples, axis=-1)
    tau = 2 * np.pi * np.arange(samples) / samples
    theta = tau + phi_tilde / g0
    base = np.exp(1j * theta)
    # P_k = J_k / (g0 + ik) with J_k = mean_j F_j e^{-ik theta_j}, k = 1..K; J_0 = 0 exactly
    # (the impetus is a total derivative).
    weights = 1 / (samples * (g0 + 1j * np.arange(1, modes + 1)))
    lead = base.shape[:-1]
    base, weights = base.reshape(-1, samples), weights.reshape(-1, modes)
    complex_force = force.reshape(-1, samples).astype(complex)
    P = np.empty(base.shape)
    P_coarse = np.empty(base.shape)
    half = modes // 2
    # Blocks of a few points keep the powers e^{ik theta_j} (block x K x n) in cache; the two
    # transforms are batched matrix products (BLAS).
    work = np.empty((min(POWER_BLOCK, base.shape[0]), _padded(modes), samples), dtype=complex)
    for start in range(0, base.shape[0], POWER_BLOCK):
        part = slice(start, start + POWER_BLOCK)
        z = base[part]
        powers = _powers(z, modes, work[: z.shape[0]])  # (points, K, n): e^{ik theta_j}
        # F is real, so conj(sum_j F_j e^{ik theta_j}) = sum_j F_j e^{-ik theta_j}.
        J = np.matmul(powers, complex_force[part, :, None])[..., 0].conj()
        Pk = (J * weights[part])[:, None, :]
        low = np.matmul(Pk[..., :half], powers[:, :half]).real[:, 0]
        high = np.matmul(Pk[..., half:], powers[:, half:]).real[:, 0]
        P_coarse[part] = 2 * low
        P[part] = 2 * (low + high)
    P, P_coarse = P.reshape(lead + (samples,)), P_coarse.reshape(lead + (samples,))
    static = force * w / np.where(massless, friction, 1.0)  # U = I/Z without inertia
    U = np.where(massless, static, P / mass_safe)
    U_coarse = np.where(massless, static, P_coarse / mass_safe)
    return U, U_coarse


#: Parameter points per block of :func:`periodic_velocity`'s powers (kept in cache).
POWER_BLOCK = 16

_POWER_STEP = 8


def _padded(count: int) -> int:
    return -(-count // _POWER_STEP) * _POWER_STEP


def _powers(base, count: int, out):
    """``base**k`` for ``k = 1..count`` into ``out[:, k - 1, :]`` (``base``: points x n).

    Sequential products within blocks of ``B = 8`` and across blocks (``base^(B m + r) =
    (base^B)^m base^r``), so the rounding error grows like ``B + K/B`` products, not ``K``.
    """
    block = _POWER_STEP
    out[:, 0, :] = base
    for r in range(1, block):
        np.multiply(out[:, r - 1, :], base, out=out[:, r, :])
    small = out[:, :block, :]
    step = out[:, block - 1:block, :].copy()
    anchor = step.copy()
    for m in range(1, out.shape[1] // block):
        np.multiply(anchor, small, out=out[:, m * block:(m + 1) * block, :])
        anchor *= step
    return out[:, :count, :]


#: Parameter points per chunk: bounds the ``points x samples x modes`` work array.
CHUNK = 256


def solve_exact(swimmer: Swimmer, model: str, *, samples: int = 128, modes: int = 48) -> Solution:
    """Mean swimming velocity of the exact periodic solution of Eq. 2.5.

    Parameters
    ----------
    swimmer : Swimmer
    model : str
    samples : int
        Phase-grid points ``n`` for ``Z, M, I``.
    modes : int
        ``theta``-harmonics ``K`` of ``P`` (``K < n/2``).

    Returns
    -------
    Solution
        ``coefficients`` are the ``tau``-harmonics of ``U`` from its samples;
        ``error_estimate`` is ``|V(K) - V(K/2)|``, a bound on the truncation error.
    """
    if not 2 <= modes < samples // 2:
        raise ValueError(f"modes = {modes} is not allowed; need 2 <= modes < samples/2 = {samples // 2}")
    flat = swimmer.ravel()
    U = np.empty(flat.shape + (samples,))
    U_coarse = np.empty_like(U)
    for start in range(0, flat.a.size, CHUNK):
        part = flat[start:start + CHUNK]
        friction, mass, drive = sample_coefficients(part, model, samples)
        U[start:start + CHUNK], U_coarse[start:start + CHUNK] = periodic_velocity(
            friction, mass, drive, part.omega, modes
        )
    U = U.reshape(swimmer.shape + (samples,))
    U_coarse = U_coarse.reshape(U.shape)
    unit = swimmer.a * swimmer.omega
    coefficients = fourier_coefficients(U) / unit[..., None]
    V = np.mean(U, axis=-1) / unit
    error = np.abs(np.mean(U_coarse, axis=-1) / unit - V)
    return Solution(
        V=V,
        model=model,
        method="exact",
        harmonics=None,
        coefficients=coefficients,
        error_estimate=error,
        swimmer=swimmer,
    )
