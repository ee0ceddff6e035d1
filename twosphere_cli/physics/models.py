"""Friction, mass and impetus of the Oseen, Oseen* and Oseen-Dipole swimmers (Sec. II).

Every function is pure and vectorized: the swimmer's parameter arrays broadcast against the
distance ``x`` or the time ``t`` (use :meth:`Swimmer.expand` to add a time axis).

The three models (SPEC section 1) share the Oseen friction matrix (Eq. 2.1) and the friction
impetus (Eq. 2.13).  They differ in the masses:

``oseen``
    bare sphere masses ``m1 = 4/3 pi a^3 rho_a``, ``m2 = 4/3 pi b^3 rho_b``, no interaction;
``oseen-star``
    effective masses ``m1*``, ``m2*`` of Eq. 2.4 (bare plus single-sphere added mass);
``oseen-dipole``
    effective masses plus the dipolar interaction of Eqs. 2.2, 2.9 and 2.12.
"""

from __future__ import annotations

import numpy as np

from ..params import Swimmer, check_model

__all__ = [
    "distance",
    "distance_rate",
    "friction_matrix",
    "mass_matrix",
    "sphere_masses",
    "friction_coefficient",
    "total_mass",
    "mass_impetus_potential",
    "mass_impetus",
    "friction_impetus",
    "friction_impetus_potential",
    "impetus",
    "impetus_of_phase",
]


# --------------------------------------------------------------------------- stroke
def distance(t, swimmer: Swimmer):
    """Centre-to-centre distance ``x(t) = d + f sin(omega t)`` (Eq. 1.1)."""
    return swimmer.d + swimmer.f * np.sin(swimmer.omega * t)


def distance_rate(t, swimmer: Swimmer):
    """``dx/dt = f omega cos(omega t)``."""
    return swimmer.f * swimmer.omega * np.cos(swimmer.omega * t)


# --------------------------------------------------------------------------- friction
def friction_matrix(x, swimmer: Swimmer):
    """Oseen friction matrix ``zeta(x)`` (Eq. 2.1), shape ``broadcast + (2, 2)``.

    Parameters
    ----------
    x : array_like
        Centre-to-centre distance, broadcasting against the swimmer's arrays.
    swimmer : Swimmer

    Returns
    -------
    numpy.ndarray
        ``12 pi eta x / (4x^2 - 9ab) [[2ax, -3ab], [-3ab, 2bx]]``.
    """
    a, b, eta = swimmer.a, swimmer.b, swimmer.eta
    x = np.asarray(x, dtype=float)
    prefactor = 12 * np.pi * eta * x / (4 * x**2 - 9 * a * b)
    diag_a, diag_b, off = prefactor * 2 * a * x, prefactor * 2 * b * x, -prefactor * 3 * a * b
    diag_a, diag_b, off = np.broadcast_arrays(diag_a, diag_b, off)
    return np.stack([np.stack([diag_a, off], -1), np.stack([off, diag_b], -1)], -2)


def friction_coefficient(x, swimmer: Swimmer):
    """Total friction coefficient ``Z = u . zeta . u`` (Eqs. 2.6, 2.10).

    ``Z(x) = 24 pi eta x ((a + b) x - 3ab) / (4x^2 - 9ab)``.
    """
    a, b = swimmer.a, swimmer.b
    x = np.asarray(x, dtype=float)
    return 24 * np.pi * swimmer.eta * x * ((a + b) * x - 3 * a * b) / (4 * x**2 - 9 * a * b)


# --------------------------------------------------------------------------- mass
def sphere_masses(swimmer: Swimmer, model: str):
    """The two sphere masses a model uses at infinite separation.

    Returns ``(m1, m2)``: the bare masses ``4/3 pi a^3 rho_a`` for ``oseen``, the effective
    masses ``m1* = 2pi/3 a^3 (2 rho_a + rho)`` of Eq. 2.4 for ``oseen-star`` and
    ``oseen-dipole``.
    """
    check_model(model)
    a3, b3 = swimmer.a**3, swimmer.b**3
    if model == "oseen":
        return 4 * np.pi / 3 * a3 * swimmer.rho_a, 4 * np.pi / 3 * b3 * swimmer.rho_b
    rho = swimmer.rho
    return (2 * np.pi / 3 * a3 * (2 * swimmer.rho_a + rho),
            2 * np.pi / 3 * b3 * (2 * swimmer.rho_b + rho))


def mass_matrix(x, swimmer: Swimmer, model: str = "oseen-dipole"):
    """Mass matrix ``m(x)``, shape ``broadcast + (2, 2)``.

    For ``oseen-dipole`` this is the dipole approximation of Eq. 2.2,

        m = 2 pi / (3x^6 - 3a^3b^3) [[a^3 (x^6 (rho + 2 rho_a) + 2 a^3 b^3 (rho - rho_a)),
                                     -3 a^3 b^3 x^3 rho], [..., b^3 (...)]],

    which tends to ``diag(m1*, m2*)`` (Eq. 2.3) at large ``x``; for the other two models it is
    ``diag(m1, m2)`` of :func:`sphere_masses` at every ``x``.
    """
    check_model(model)
    x = np.asarray(x, dtype=float)
    if model != "oseen-dipole":
        m1, m2 = sphere_masses(swimmer, model)
        m1, m2, zero = np.broadcast_arrays(m1 + 0 * x, m2 + 0 * x, 0 * x)
        return np.stack([np.stack([m1, zero], -1), np.stack([zero, m2], -1)], -2)
    a3, b3, rho = swimmer.a**3, swimmer.b**3, swimmer.rho
    x3, x6 = x**3, x**6
    prefactor = 2 * np.pi / (3 * x6 - 3 * a3 * b3)
    m11 = prefactor * a3 * (x6 * (rho + 2 * swimmer.rho_a) + 2 * a3 * b3 * (rho - swimmer.rho_a))
    m22 = prefactor * b3 * (x6 * (rho + 2 * swimmer.rho_b) + 2 * a3 * b3 * (rho - swimmer.rho_b))
    m12 = -prefactor * 3 * a3 * b3 * x3 * rho
    m11, m22, m12 = np.broadcast_arrays(m11, m22, m12)
    return np.stack([np.stack([m11, m12], -1), np.stack([m12, m22], -1)], -2)


def total_mass(x, swimmer: Swimmer, model: str = "oseen-dipole"):
    """Total mass ``M = u . m . u`` (Eqs. 2.6, 2.9).

    ``M(x) = m1* + m2* - 2 pi rho a^3 b^3 (2x^3 - a^3 - b^3) / (x^6 - a^3 b^3)`` for
    ``oseen-dipole``; ``m1 + m2`` (constant) for the other two models.
    """
    m1, m2 = sphere_masses(swimmer, model)
    x = np.asarray(x, dtype=float)
    if model != "oseen-dipole":
        return m1 + m2 + 0 * x
    a3, b3 = swimmer.a**3, swimmer.b**3
    return m1 + m2 - 2 * np.pi * swimmer.rho * a3 * b3 * (2 * x**3 - a3 - b3) / (x**6 - a3 * b3)


# --------------------------------------------------------------------------- impetus
def _mass_difference(x, swimmer: Swimmer, model: str):
    """``m11(x) - m22(x)``: the bracket multiplying ``f omega cos / 2`` in Eq. 2.12."""
    m1, m2 = sphere_masses(swimmer, model)
    x = np.asarray(x, dtype=float)
    if model != "oseen-dipole":
        return m1 - m2 + 0 * x
    a3, b3 = swimmer.a**3, swimmer.b**3
    return m1 - m2 + 2 * np.pi * swimmer.rho * a3 * b3 * (a3 - b3) / (x**6 - a3 * b3)


def mass_impetus_potential(t, swimmer: Swimmer, model: str = "oseen-dipole"):
    """``G_m(t)`` with ``I_m = dG_m/dt`` (Eqs. 2.11, 2.12).

    ``G_m = 1/2 f omega cos(omega t) [m1* - m2* - 2 pi rho a^3 b^3 (a^3 - b^3)/(a^3 b^3 - x^6)]``
    for ``oseen-dipole``; without the interaction term (and with the model's masses) for the
    other two.  It equals ``-u . m . d'`` of Eq. 2.7.
    """
    x = distance(t, swimmer)
    return 0.5 * distance_rate(t, swimmer) * _mass_difference(x, swimmer, model)


def mass_impetus(t, swimmer: Swimmer, model: str = "oseen-dipole"):
    """Mass impetus ``I_m = dG_m/dt`` (Eq. 2.11), differentiated analytically."""
    check_model(model)
    phase = swimmer.omega * t
    sin, cos = np.sin(phase), np.cos(phase)
    return _mass_impetus_of_stroke(swimmer.d + swimmer.f * sin, sin, cos, swimmer, model)


def _mass_impetus_of_stroke(x, sin, cos, swimmer: Swimmer, model: str):
    """:func:`mass_impetus` at distance ``x`` and stroke phase ``sin, cos`` of ``omega t``."""
    rate = swimmer.f * swimmer.omega * cos
    acceleration = -swimmer.f * swimmer.omega**2 * sin
    difference = _mass_difference(x, swimmer, model)
    if model == "oseen-dipole":
        a3, b3 = swimmer.a**3, swimmer.b**3
        slope = -12 * np.pi * swimmer.rho * a3 * b3 * (a3 - b3) * x**5 / (x**6 - a3 * b3) ** 2
    else:
        slope = 0.0
    return 0.5 * (acceleration * difference + rate**2 * slope)


def friction_impetus(t, swimmer: Swimmer):
    """Friction impetus ``I_f = -u . zeta . d'`` (Eq. 2.13).

    ``I_f(t) = 12 pi eta omega (a - b) f cos(omega t) x^2 / (4x^2 - 9ab)``.
    """
    return _friction_impetus_of_stroke(distance(t, swimmer), np.cos(swimmer.omega * t), swimmer)


def _friction_impetus_of_stroke(x, cos, swimmer: Swimmer):
    """:func:`friction_impetus` at distance ``x`` and ``cos(omega t)``."""
    a, b = swimmer.a, swimmer.b
    return 12 * np.pi * swimmer.eta * (a - b) * (swimmer.f * swimmer.omega * cos) * x**2 / (
        4 * x**2 - 9 * a * b
    )


def friction_impetus_potential(t, swimmer: Swimmer):
    """``G_f(t)`` with ``I_f = dG_f/dt`` (Eqs. 2.14, 2.15).

    ``G_f = 3 pi eta (a - b) [x + 3/4 sqrt(ab) log((3 sqrt(ab) + 2d)(3 sqrt(ab) - 2x) /
    ((3 sqrt(ab) - 2d)(3 sqrt(ab) + 2x)))]``.  Both logarithm arguments' factors
    ``3 sqrt(ab) - 2x`` and ``3 sqrt(ab) - 2d`` are negative for non-overlapping spheres, so
    their ratio is taken first.
    """
    a, b, d = swimmer.a, swimmer.b, swimmer.d
    x = distance(t, swimmer)
    s = 3 * np.sqrt(a * b)
    ratio = (s + 2 * d) / (s + 2 * x) * ((2 * x - s) / (2 * d - s))
    return 3 * np.pi * swimmer.eta * (a - b) * (x + 0.75 * np.sqrt(a * b) * np.log(ratio))


def impetus(t, swimmer: Swimmer, model: str = "oseen-dipole"):
    """Impetus ``I(t) = dG_m/dt + I_f`` driving Eq. 2.5 (Eqs. 2.7, 2.10-2.13)."""
    check_model(model)
    phase = swimmer.omega * t
    return impetus_of_phase(np.sin(phase), np.cos(phase), swimmer, model)


def impetus_of_phase(sin, cos, swimmer: Swimmer, model: str = "oseen-dipole"):
    """:func:`impetus` given ``sin(omega t)`` and ``cos(omega t)`` (no trigonometry here).

    For sampling on a fixed phase grid, where the sines and cosines are computed once.
    """
    x = swimmer.d + swimmer.f * sin
    return _mass_impetus_of_stroke(x, sin, cos, swimmer, model) + _friction_impetus_of_stroke(
        x, cos, swimmer
    )
