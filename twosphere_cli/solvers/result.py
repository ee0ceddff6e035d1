"""The one result type every solution method returns."""

from __future__ import annotations

import dataclasses
from typing import Optional

import numpy as np

from ..params import _FIELDS, Swimmer, _unchecked
from ..physics.moments import Moments

__all__ = ["ScalingForm", "Solution", "scaling_form", "flat_view"]


def flat_view(swimmer: Swimmer) -> Swimmer:
    """``swimmer`` with 1-D fields, as views where possible (unlike :meth:`Swimmer.ravel`,
    broadcast fields of a 1-D swimmer are not copied)."""
    return _unchecked(swimmer, {name: getattr(swimmer, name).reshape(-1) for name in _FIELDS})


@dataclasses.dataclass(frozen=True)
class ScalingForm:
    """The first-harmonic scaling form ``V^(1) = A R / (B + C R^2)`` (Eqs. 4.5-4.8).

    ``A, B, C`` do not depend on ``R``; ``R_x = sqrt(B/C)`` and ``V_x = A R_x / (2B)``
    (Eq. 4.6) locate the maximum over ``R``, and ``half_width = 2 sqrt(3) R_x`` is the full
    width of ``V^(1)(R)`` at half maximum (Eq. 4.7).
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray

    @property
    def R_x(self) -> np.ndarray:
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.sqrt(self.B / self.C)

    @property
    def V_x(self) -> np.ndarray:
        with np.errstate(divide="ignore", invalid="ignore"):
            return self.A * self.R_x / (2 * self.B)

    @property
    def half_width(self) -> np.ndarray:
        return 2 * np.sqrt(3) * self.R_x

    def velocity(self, R) -> np.ndarray:
        """``V^(1)(R) = A R / (B + C R^2)`` (Eq. 4.5) at any ``R``."""
        R = np.asarray(R, dtype=float)
        return self.A * R / (self.B + self.C * R**2)


def scaling_form(moments: Moments, swimmer: Swimmer) -> ScalingForm:
    """``A, B, C`` of Eq. 4.5 from the dimensional first-harmonic moments.

    The denominator of Eq. 3.5 divided by ``(eta a)^3`` is ``B + C R^2`` with
    ``B = z0 (2 z0^2 - z1s^2)`` (friction only) and ``C R^2`` the mass part; the numerator
    divided by ``(eta a)^3 a omega`` is ``A R``.  ``A`` and ``C`` are undefined (NaN) where
    ``R = 0`` (a fluid of zero density).
    """
    Z0, Z1s, M0, M1s = moments.Z0, moments.Z1s, moments.M0, moments.M1s
    omega, a, eta = swimmer.omega, swimmer.a, swimmer.eta
    friction_unit = (eta * a) ** 3
    R = swimmer.R
    with np.errstate(divide="ignore", invalid="ignore"):
        R_safe = np.where(R > 0, R, np.nan)
        B = Z0 * (2 * Z0**2 - Z1s**2) / friction_unit
        C = omega**2 * M0 * (2 * M0 * Z0 - M1s * Z1s) / (friction_unit * R_safe**2)
        A = -Z1s * (Z0 * moments.I1s + omega * M0 * moments.I1c) / (
            friction_unit * a * omega * R_safe
        )
    return ScalingForm(A=A, B=B, C=C)


@dataclasses.dataclass(frozen=True)
class Solution:
    """Periodic solution of Eq. 2.5 for a parameter array, by one method.

    Attributes
    ----------
    V : numpy.ndarray
        Velocity function ``mean(U_sw) / (a omega)`` (Eq. 1.2).
    model, method : str
        The model (SPEC section 1) and the method (SPEC section 3) that produced it.
    harmonics : int or None
        The order ``N`` of the ``harmonics`` method (1 for ``first-harmonic``, ``None`` for
        ``exact``).
    coefficients : numpy.ndarray
        One-sided complex Fourier coefficients ``u_k``, ``k = 0..K`` (trailing axis), of the
        swimming velocity in units of ``a omega``:
        ``U_sw(t) / (a omega) = u_0 + 2 Re sum_{k>=1} u_k exp(i k omega t)``.
    error_estimate : numpy.ndarray
        Estimated absolute error of ``V`` as a solution of Eq. 2.5 (the change on lowering
        the resolution; NaN for ``first-harmonic``, which is an approximation, not a
        discretization).
    scaling : ScalingForm or None
        ``A, B, C`` and ``R_x, V_x``, half width, for ``first-harmonic``.
    moments : Moments or None
        The first-harmonic moments used by ``first-harmonic``.
    swimmer : Swimmer
    """

    V: np.ndarray
    model: str
    method: str
    harmonics: Optional[int]
    coefficients: np.ndarray
    error_estimate: np.ndarray
    swimmer: Swimmer
    scaling: Optional[ScalingForm] = None
    moments: Optional[Moments] = None

    @property
    def U0(self) -> np.ndarray:
        """Mean swimming velocity ``U_0`` in units of ``a omega`` (equals ``V``)."""
        return self.coefficients[..., 0].real

    @property
    def U1c(self) -> np.ndarray:
        """Cosine coefficient of the swimming velocity, units of ``a omega`` (Eq. 3.2)."""
        return 2 * self.coefficients[..., 1].real

    @property
    def U1s(self) -> np.ndarray:
        """Sine coefficient of the swimming velocity, units of ``a omega`` (Eq. 3.2)."""
        return -2 * self.coefficients[..., 1].imag

    def swim_velocity(self, t) -> np.ndarray:
        """Periodic swimming velocity ``U_sw(t)`` in the swimmer's units.

        ``t`` broadcasts against a trailing axis: the result has shape
        ``V.shape + np.shape(t)``.
        """
        t = np.asarray(t, dtype=float)
        swimmer = self.swimmer.expand(t.ndim)
        k = np.arange(self.coefficients.shape[-1])
        phase = np.exp(1j * k * (swimmer.omega * t)[..., None])
        coefficients = self.coefficients.reshape(
            self.coefficients.shape[:-1] + (1,) * t.ndim + self.coefficients.shape[-1:]
        )
        weights = np.where(k == 0, 1.0, 2.0)
        series = np.sum(weights * coefficients * phase, axis=-1).real
        return series * swimmer.a * swimmer.omega
