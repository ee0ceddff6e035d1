"""Expansion of the first-harmonic velocity in the stroke amplitude (Sec. V, Eqs. 5.1-5.19).

The moments of Eq. 4.1 are expanded in ``eps = f/a`` at fixed ``xi = b/a``, ``delta = d/a``:

    z0   = z0_0 + eps^2 z0_2 + ...          z1s  = eps z1s_1 + eps^3 z1s_3 + ...
    m0i  = m0i_0 + eps^2 m0i_2 + ...        m1s  = eps m1s_1 + eps^3 m1s_3 + ...
    j1sm = eps j1sm_1 + eps^3 j1sm_3 + ...  j1c  = eps j1c_1 + eps^3 j1c_3 + ...

and substituted into ``V^(1) = A R / (B + C R^2)`` (Eqs. 4.3, 4.5).  As the paper recommends
(Sec. V), the scale number ``R`` is kept exact and only ``A, B, C`` are expanded:
``A = A2 eps^2 + A4 eps^4``, ``B = B0 + B2 eps^2``, ``C = C0 + C2 eps^2``.  This gives both the
Taylor coefficients ``v2, v4`` of Eq. 5.1 and the paper's Fig. 2 "expanded" curve.

Units and normalization
-----------------------
Every coefficient is a function of ``(xi, delta)`` only: the functions here are the paper's
formulas in units ``a = 1``.  The printed dimensional forms (Eqs. 5.3-5.19, in ``a, b, d``)
are homogeneous of degree zero in the lengths by dimension counting (the moments of
Eq. 4.1 are dimensionless), so they are the ``a = 1`` forms in ``xi = b/a``,
``delta = d/a``.  A misprinted power of ``a`` would break that count, which is where it
would show; the numerical check cannot show one, the code being typed at ``a = 1``.  The
coefficients agree with a numerical expansion of the quadrature moments
(tests/test_expansion.py; for dimensional swimmers such as ``a = 8, b = 5, d = 28`` that
checks the scaling of Eq. 4.1); no misprint was found in them (only a sign in the
root-sum form of ``mu_1``, Eq. 5.13, see :func:`expansion_coefficients` and
docs/errata.md, entry ``eq-5.13``).

Models: the coefficients are the paper's, for its three models
(:class:`~twosphere_cli.physics.models.OseenModel`: bare or effective masses, with or
without the dipole); another model is refused with a ``ValueError`` naming it (its
``V(eps)`` can still be tabulated by the solvers, which :func:`expansion_table` does for
the ``V1`` and ``V_exact`` columns of any model).

``A, B, C`` here follow the normalization of Eqs. 6.7-6.9 (``B0 = z0_0^3``,
``C0 = m0_0^2 z0_0``), which is one half of the ``A, B, C`` of
:class:`twosphere_cli.solvers.ScalingForm` (``B = z0 (2 z0^2 - z1s^2)``); ``V`` is the same.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pandas as pd

from ..errors import ParameterError
from ..physics.parameters import Swimmer
from ..physics.models import paper_model
from ..solvers import UNTRUSTED, flag_non_finite, solve, status_notes

__all__ = [
    "ExpansionCoefficients",
    "expansion_coefficients",
    "mass_coefficients",
    "VelocityExpansion",
    "velocity_expansion",
    "expanded_velocity",
    "expansion_table",
]

PI = np.pi


@dataclasses.dataclass(frozen=True)
class ExpansionCoefficients:
    """Taylor coefficients in ``eps`` of the dimensionless moments of Eq. 4.1 (Sec. V).

    Units ``a = 1``: every field is a function of ``xi = b/a`` and ``delta = d/a``.
    ``z0_0, z0_2`` (Eqs. 5.2-5.4), ``z1s_1, z1s_3`` (5.5, 5.6), ``m0i_0, m0i_2`` (5.7-5.9),
    ``m1s_1, m1s_3`` (5.11-5.15), ``j1sm_1, j1sm_3`` (5.16, 5.17), ``j1c_1, j1c_3`` (5.18, 5.19).
    """

    z0_0: np.ndarray
    z0_2: np.ndarray
    z1s_1: np.ndarray
    z1s_3: np.ndarray
    m0i_0: np.ndarray
    m0i_2: np.ndarray
    m1s_1: np.ndarray
    m1s_3: np.ndarray
    j1sm_1: np.ndarray
    j1sm_3: np.ndarray
    j1c_1: np.ndarray
    j1c_3: np.ndarray


def _groups(xi, delta):
    xi, delta = np.broadcast_arrays(np.asarray(xi, dtype=float), np.asarray(delta, dtype=float))
    if np.any(xi <= 0) or np.any(delta <= 1 + xi):
        raise ParameterError("need xi > 0 and delta > 1 + xi (spheres apart at rest)")
    return xi, delta


def expansion_coefficients(xi, delta) -> ExpansionCoefficients:
    """The Sec. V coefficients at ``(xi, delta)``, in units ``a = 1`` (Eqs. 5.3-5.19).

    Parameters
    ----------
    xi, delta : array_like
        ``b/a`` and ``d/a`` (broadcast together), ``delta > 1 + xi``.

    Returns
    -------
    ExpansionCoefficients

    Notes
    -----
    The printed formulas are used with ``a = 1, b = xi, d = delta``.  They are homogeneous of
    degree zero in ``(a, b, d)``, so this is no restriction: the dimensional coefficient is
    the same function of the ratios.  ``m1s_1`` and ``m1s_3`` use the closed forms of the root
    sums ``mu_1 .. mu_4`` (right-hand sides of Eqs. 5.13, 5.15), with
    ``alpha = 1``, ``beta = sqrt(xi)``.  Each formula was checked against a polynomial fit in
    ``eps`` of the quadrature moments (tests/test_expansion.py); none needed correction.

    One inconsistency inside Eq. 5.13: the printed root sum
    ``mu_1 = sum_j [w_j (d - (-1)^j w_j^2 alpha beta)^2]^(-1)`` equals *minus* its printed
    closed form ``-36 d^5 alpha^5 beta^5/(d^6 - a^3 b^3)^2``.  The closed form is the right
    one (it reproduces the quadrature ``m1s_1``), so the sum lacks a minus sign; the sums of
    ``mu_2, mu_3, mu_4`` agree with their closed forms (docs/errata.md, entry ``eq-5.13``).

    References
    ----------
    .. [1] B. U. Felderhof, "Optimizing the mean swimming velocity of a model two-sphere
       swimmer", arXiv:2206.05272 (2022), Eqs. 5.2-5.19.
    """
    b, d = _groups(xi, delta)
    ab = b  # a = 1
    beta = np.sqrt(b)
    f1 = 4 * d**2 - 9 * ab  # friction denominator 4d^2 - 9ab
    s3 = b**3 - d**6  # a^3 b^3 - d^6, dipole denominator
    z0_0 = 6 * PI * (1 + b) - 18 * PI * b * (4 * d - 3 - 3 * b) / f1  # Eq. 5.3
    z0_2 = 36 * PI * b / f1**3 * ((36 * d**2 + 27 * ab) * (1 + b) - 108 * ab * d - 16 * d**3)  # 5.4
    z1s_1 = 72 * PI * ab * (2 * d - 3) * (2 * d - 3 * b) / f1**2  # Eq. 5.6
    z1s_3 = 216 * PI * b / f1**4 * (
        81 * ab**2 - 108 * ab * d * (1 + b) + 216 * ab * d**2 - 48 * (1 + b) * d**3 + 16 * d**4
    )
    m0i_0 = -2 * PI * b**3 * (1 + b**3 - 2 * d**3) / s3  # Eq. 5.8
    m0i_2 = 3 * PI * b**3 * d / s3**3 * (  # Eq. 5.9
        2 * b**6 - 5 * b**3 * (1 + b**3) * d**3 + 18 * b**3 * d**6 - 7 * (1 + b**3) * d**9
        + 4 * d**12
    )
    # Eqs. 5.12-5.15 with alpha = 1, alpha^6 + beta^6 = 1 + b^3, alpha^3 beta^3 = b^1.5.
    t3 = d**6 - b**3
    mu1 = -36 * d**5 * beta**5 / t3**2
    mu2 = 18 * d**2 * ab * (d**6 + b**3) / t3**2
    mu3 = -18 * d**3 * beta * b**2 * (14 * d**12 + 35 * d**6 * b**3 + 5 * b**6) / t3**4
    mu4 = 4.5 * ab * (10 * d**18 + 125 * d**12 * b**3 + 80 * d**6 * b**6 + b**9) / t3**4
    m1s_1 = PI / 3 * beta * ((1 + b**3) * mu1 + 2 * b**1.5 * mu2)
    m1s_3 = PI / 3 * beta * ((1 + b**3) * mu3 + 2 * b**1.5 * mu4)
    j1sm_1 = PI * b**3 * (1 - b**3) / s3  # Eq. 5.17
    j1sm_3 = 0.75 * PI * b**3 * d**4 * (1 - b**3) * (5 * b**3 + 7 * d**6) / s3**3
    j1c_1 = 12 * PI * d**2 * (1 - b) / f1  # Eq. 5.19
    j1c_3 = 81 * PI * b * (1 - b) * (3 * ab + 4 * d**2) / f1**3
    return ExpansionCoefficients(
        z0_0=z0_0, z0_2=z0_2, z1s_1=z1s_1, z1s_3=z1s_3, m0i_0=m0i_0, m0i_2=m0i_2,
        m1s_1=m1s_1, m1s_3=m1s_3, j1sm_1=j1sm_1, j1sm_3=j1sm_3, j1c_1=j1c_1, j1c_3=j1c_3,
    )


def mass_coefficients(xi, sigma_a=1.0, sigma_b=1.0, model="oseen-dipole"):
    """Scaled sphere masses ``(mu_a, mu_b) = (m1, m2) / (rho a^3)`` of a model (Eq. 2.4).

    The model's own :meth:`~twosphere_cli.physics.models.Model.sphere_masses` in units
    ``a = rho = 1``: ``oseen`` gives the bare ``4 pi/3 sigma_a``, ``4 pi/3 xi^3 sigma_b``;
    ``oseen-star`` and ``oseen-dipole`` the effective ``4 pi/3 sigma_a*``,
    ``4 pi/3 xi^3 sigma_b*`` with ``sigma* = sigma + 1/2`` (Eq. 6.2).
    """
    model = paper_model(model, "the Sec. V-VI expansions")
    xi, sigma_a, sigma_b = np.broadcast_arrays(*(np.asarray(v, dtype=float)
                                                 for v in (xi, sigma_a, sigma_b)))
    unit = Swimmer.from_groups(xi=xi, delta=1 + 2 * xi, eps=0.0, R=1.0, sigma_a=sigma_a,
                               sigma_b=sigma_b)
    return model.sphere_masses(unit)


@dataclasses.dataclass(frozen=True)
class VelocityExpansion:
    """``V^(1) = A R/(B + C R^2)`` with expanded coefficients, and ``v2, v4`` (Eq. 5.1).

    ``A = A2 eps^2 + A4 eps^4 + O(eps^6)``, ``B = B0 + B2 eps^2 + O(eps^4)``,
    ``C = C0 + C2 eps^2 + O(eps^4)`` in the normalization of Eqs. 6.7-6.9 (half of
    :class:`~twosphere_cli.solvers.ScalingForm`'s ``A, B, C``).  ``m0_0, m0_2`` are the
    expansion of the scaled mean mass ``m0`` (Eqs. 3.16, 5.10).
    """

    v2: np.ndarray
    v4: np.ndarray
    A2: np.ndarray
    A4: np.ndarray
    B0: np.ndarray
    B2: np.ndarray
    C0: np.ndarray
    C2: np.ndarray
    m0_0: np.ndarray
    m0_2: np.ndarray
    R: np.ndarray


def velocity_expansion(*, xi, delta, R, sigma_a=1.0, sigma_b=1.0,
                       model="oseen-dipole") -> VelocityExpansion:
    """Expansion of the first-harmonic ``V^(1)`` (Eq. 4.3) to ``eps^4`` (Sec. V, Eq. 5.1).

    Parameters
    ----------
    xi, delta : array_like
        ``b/a``, ``d/a``.
    R : array_like
        Scale number ``a^2 omega rho / eta`` (kept exact).
    sigma_a, sigma_b : array_like
        ``rho_a/rho``, ``rho_b/rho``.
    model : str or OseenModel
        One of the paper's models: without the dipole ``j1sm = m0i = m1s = 0`` (Sec. VI);
        the model's masses (bare or effective) enter ``mu_a, mu_b``.

    Returns
    -------
    VelocityExpansion
        ``v2, v4`` with ``V^(1) = v2 eps^2 + v4 eps^4 + O(eps^6)``.

    Notes
    -----
    Eq. 4.3 written as ``V^(1) = A R/(B + C R^2)`` with (halved, as Eq. 6.9)
    ``A = z1s [eps z0 (mu_a - mu_b)/2 - z0 j1sm - m0 j1c] / 2``,
    ``B = z0^3 - z0 z1s^2/2``, ``C = m0^2 z0 - m0 m1s z1s/2``, where
    ``mu_a - mu_b = 2 pi/3 (1 - xi^3 + 2 sigma_a - 2 xi^3 sigma_b)`` for the effective masses.
    Then ``v2 = A2 R/D`` and ``v4 = A4 R/D - A2 R (B2 + C2 R^2)/D^2``, ``D = B0 + C0 R^2``
    (evaluated with numerator and denominator divided by ``R``, so that ``R ~ 1e300`` does
    not overflow).

    References
    ----------
    .. [1] B. U. Felderhof, "Optimizing the mean swimming velocity of a model two-sphere
       swimmer", arXiv:2206.05272 (2022), Eqs. 4.3, 5.1.
    """
    model = paper_model(model, "the Sec. V expansion coefficients")
    c = expansion_coefficients(xi, delta)
    dipole = model.dipole
    zero = np.zeros_like(c.z0_0)
    m0i_0, m0i_2 = (c.m0i_0, c.m0i_2) if dipole else (zero, zero)
    m1s_1 = c.m1s_1 if dipole else zero
    j1sm_1, j1sm_3 = (c.j1sm_1, c.j1sm_3) if dipole else (zero, zero)
    mu_a, mu_b = mass_coefficients(xi, sigma_a, sigma_b, model)
    R = np.asarray(R, dtype=float)
    m0_0, m0_2 = mu_a + mu_b + m0i_0, m0i_2
    half_difference = (mu_a - mu_b) / 2
    # Bracket of A = b1 eps + b3 eps^3 (impetus terms, Eq. 4.3).
    b1 = c.z0_0 * half_difference - c.z0_0 * j1sm_1 - m0_0 * c.j1c_1
    b3 = (c.z0_2 * half_difference - c.z0_0 * j1sm_3 - c.z0_2 * j1sm_1
          - m0_0 * c.j1c_3 - m0_2 * c.j1c_1)
    A2 = c.z1s_1 * b1 / 2
    A4 = (c.z1s_1 * b3 + c.z1s_3 * b1) / 2
    B0 = c.z0_0**3
    B2 = 3 * c.z0_0**2 * c.z0_2 - c.z0_0 * c.z1s_1**2 / 2
    C0 = m0_0**2 * c.z0_0
    C2 = 2 * m0_0 * m0_2 * c.z0_0 + m0_0**2 * c.z0_2 - m0_0 * m1s_1 * c.z1s_1 / 2
    with np.errstate(divide="ignore", invalid="ignore"):
        # divided by R: D/R = B0/R + C0 R does not overflow at R ~ 1e300 (R = 0: v = 0)
        inverse = np.where(R > 0, 1 / np.where(R > 0, R, 1.0), np.inf)
        D = B0 * inverse + C0 * R
        v2 = np.where(R > 0, A2 / D, 0.0)
        v4 = np.where(R > 0, A4 / D - v2 * (B2 * inverse + C2 * R) / D, 0.0)
    return VelocityExpansion(v2=v2, v4=v4, A2=A2, A4=A4, B0=B0, B2=B2, C0=C0, C2=C2,
                             m0_0=m0_0, m0_2=m0_2, R=R)


def expanded_velocity(eps, *, xi, delta, R, sigma_a=1.0, sigma_b=1.0, model="oseen-dipole"):
    """``V^(1)`` with ``A, B, C`` expanded in ``eps`` and ``R`` exact (Sec. V, Fig. 2 dashed).

    ``V = (A2 eps^2 + A4 eps^4) R / (B0 + B2 eps^2 + (C0 + C2 eps^2) R^2)``; it differs from
    the full ``V^(1)`` (Eq. 4.3) by ``O(eps^6)``.  See :func:`velocity_expansion`.
    """
    return _expanded_velocity(velocity_expansion(xi=xi, delta=delta, R=R, sigma_a=sigma_a,
                                                 sigma_b=sigma_b, model=model), eps)


def _expanded_velocity(e: VelocityExpansion, eps) -> np.ndarray:
    """:func:`expanded_velocity` from the coefficients ``e`` already computed."""
    eps2 = np.asarray(eps, dtype=float) ** 2
    with np.errstate(divide="ignore", invalid="ignore"):  # divided by R, as in v2 and v4
        inverse = np.where(e.R > 0, 1 / np.where(e.R > 0, e.R, 1.0), np.inf)
        value = ((e.A2 + e.A4 * eps2) * eps2
                 / ((e.B0 + e.B2 * eps2) * inverse + (e.C0 + e.C2 * eps2) * e.R))
    return np.where(e.R > 0, value, 0.0)


def expansion_table(*, xi, delta, R, sigma_a, sigma_b, model, eps) -> pd.DataFrame:
    """Fig. 2 data: the full ``V^(1)``, its expansions and the exact ``V`` against ``eps``.

    Parameters
    ----------
    xi, delta, R, sigma_a, sigma_b : float
        One swimmer (the groups of Eq. 4.4).
    model : str or Model
        One of the paper's models (the expansion's coefficients are theirs).
    eps : array_like
        Amplitudes, ``0 <= eps <= delta - 1 - xi``.

    Returns
    -------
    pandas.DataFrame
        One row per ``eps``: ``eps``, ``V1`` (full first harmonic, Eq. 4.3), ``V1_expanded``
        (:func:`expanded_velocity`), ``V_eps2 = v2 eps^2``, ``V_eps4 = v2 eps^2 + v4 eps^4``
        (Eq. 5.1), ``V_exact`` (exact periodic solution of Eq. 2.5), ``status`` (of the two
        solutions; ``NON_FINITE_OUTPUT`` also where an expanded column overflowed) and
        ``note``.
    """
    eps = np.atleast_1d(np.asarray(eps, dtype=float))
    groups = dict(xi=xi, delta=delta, R=R, sigma_a=sigma_a, sigma_b=sigma_b)
    swimmer = Swimmer.from_groups(eps=eps, **groups)
    with np.errstate(all="ignore"):  # overflow is reported in the status
        e = velocity_expansion(model=model, **groups)
        columns = {
            "eps": eps,
            "V1_expanded": _expanded_velocity(e, eps),
            "V_eps2": e.v2 * eps**2,
            "V_eps4": e.v2 * eps**2 + e.v4 * eps**4,
        }
    first, exact = solve(swimmer, model, "first-harmonic"), solve(swimmer, model, "exact")
    table = pd.DataFrame({"eps": eps, "V1": first.V, **{k: v for k, v in columns.items()
                                                        if k != "eps"}, "V_exact": exact.V})
    status = (first.status | exact.status) & int(UNTRUSTED)
    expanded = np.stack([np.asarray(columns[k], dtype=float) for k in
                         ("V1_expanded", "V_eps2", "V_eps4")])
    status = flag_non_finite(status, *expanded)
    table["status"] = status
    table["note"] = status_notes(status, exact.error_estimate)
    return table
