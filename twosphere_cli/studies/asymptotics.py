"""Small-amplitude theory of the mean swimming velocity (Sec. VI, Eqs. 6.1-6.16).

Two levels of approximation:

* ``V_as`` (Eq. 6.1): small amplitude *and* large distance, to order ``f^2/d^2``; identical
  for the Oseen* and Oseen-Dipole models.  With bare instead of effective densities it is
  the earlier result of Hubert et al. (``variant="hubert"``).
* ``V_2 = v2 eps^2`` (Eqs. 6.7-6.16): small amplitude at any distance, for each model.  The
  first-harmonic approximation is exact at this order (Sec. VI).

Throughout, ``sigma* = sigma + 1/2`` (Eq. 6.2) and the velocity function is
``V = mean(U_sw)/(a omega)``.  ``A2`` and ``V_2x`` are reported *per* ``eps^2`` (the paper's
Eqs. 6.8 and 6.10 carry the factor ``eps^2``).

Models: these closed forms are the paper's, for its three models (the added mass and the
dipole are read from the :class:`~twosphere_cli.physics.models.OseenModel`); another model
is refused with a ``ValueError`` naming it.  Two misprints are corrected (docs/errata.md,
entries ``eq-6.8`` and ``eq-6.16``).

References
----------
.. [1] B. U. Felderhof, "Optimizing the mean swimming velocity of a model two-sphere
   swimmer", arXiv:2206.05272 (2022), Sec. VI.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pandas as pd

from ..errors import ParameterError
from ..physics.models import OSEEN, paper_model
from ..solvers import Status, flag_non_finite, status_notes
from ..solvers.result import rational_peak
from .expansion import expansion_coefficients, mass_coefficients
from .optimize import maximize, search_extremum

__all__ = [
    "VARIANTS",
    "ROUTES",
    "effective_densities",
    "asymptotic_velocity",
    "asymptotic_low_frequency",
    "asymptotic_high_frequency",
    "AsymptoticPeak",
    "asymptotic_peak",
    "optimal_asymptotic_ratio",
    "asymptotic_optimum",
    "SmallAmplitudePeak",
    "small_amplitude_peak",
    "small_amplitude_velocity",
    "SmallAmplitudeOptimum",
    "optimize_small_amplitude",
    "small_amplitude_optimum_table",
]

PI = np.pi

#: Variants of Eq. 6.1: effective densities ``sigma* = sigma + 1/2`` (Oseen*, equally
#: Oseen-Dipole) or bare densities (Hubert et al., equally the bare-mass ``oseen`` model).
#: Any of the paper's models is accepted too (its added mass is used).
VARIANTS = ("oseen-star", "oseen-dipole", "hubert", "oseen")

#: Routes to ``A2`` (Eq. 6.8 or the closed forms 6.13-6.16), corrected or as printed.
ROUTES = ("general", "closed-form", "printed-general", "printed-closed-form")


def effective_densities(sigma_a, sigma_b, variant="oseen-star"):
    """``(sigma_a*, sigma_b*)`` of Eq. 6.2, or the bare ``(sigma_a, sigma_b)`` for Hubert.

    ``variant`` in :data:`VARIANTS` (or a paper model): the model's single-sphere added mass
    (``1/2`` for ``"oseen-star"``/``"oseen-dipole"``, Eq. 2.4) is added to the densities;
    ``"hubert"`` (Hubert et al.) means the bare densities, those of the ``oseen`` model.
    """
    if isinstance(variant, str) and variant == "hubert":
        model = OSEEN
    else:
        try:
            model = paper_model(variant, "the small-amplitude laws of Sec. VI")
        except ValueError:
            if isinstance(variant, str):
                raise ParameterError(f"variant = {variant!r} is not known; allowed: "
                                     f"{', '.join(VARIANTS)}") from None
            raise
    added = model.added_mass
    return np.asarray(sigma_a, dtype=float) + added, np.asarray(sigma_b, dtype=float) + added


def asymptotic_velocity(*, xi, delta, eps, R, sigma_a=1.0, sigma_b=1.0, variant="oseen-star"):
    """``V_as``, small amplitude and large distance (Eq. 6.1).

    ``V_as = 27 xi^2/(1+xi) (s_a - xi^2 s_b) / (81 (1+xi)^2 + 4 (s_a + xi^3 s_b)^2 R^2)
    (eps/delta)^2 R`` with ``s = sigma*`` (Eq. 6.2), or ``s = sigma`` for
    ``variant="hubert"`` (Hubert et al.; Sec. VI below Eq. 6.4).

    Parameters
    ----------
    xi, delta, eps, R : array_like
        ``b/a``, ``d/a``, ``f/a`` and ``a^2 omega rho/eta``.
    sigma_a, sigma_b : array_like
        ``rho_a/rho``, ``rho_b/rho``.
    variant : str
        One of :data:`VARIANTS`.
    """
    s_a, s_b = effective_densities(sigma_a, sigma_b, variant)
    xi, R = np.asarray(xi, dtype=float), np.asarray(R, dtype=float)
    ratio2 = (np.asarray(eps, dtype=float) / np.asarray(delta, dtype=float)) ** 2
    # A R/(B + C R^2) without overflow of R^2 (V = 0 at R > 1e155 before)
    return rational_peak(27 * xi**2 / (1 + xi) * (s_a - xi**2 * s_b) * ratio2,
                         81 * (1 + xi) ** 2, 4 * (s_a + xi**3 * s_b) ** 2, R)


def asymptotic_low_frequency(*, xi, delta, eps, R, sigma_a=1.0, sigma_b=1.0,
                             variant="oseen-star"):
    """Leading term of ``V_as`` as ``R -> 0`` (large viscosity or low frequency; Eq. 6.3).

    ``V_as ~ xi^2 (s_a - xi^2 s_b) / (3 (1+xi)^3) (eps/delta)^2 R``, the dimensionless form of
    Eq. 6.3, ``V ~ (1/3) a b^2/(a+b)^3 (a^2 rho_a* - b^2 rho_b*) omega f^2/(eta d^2)``
    (``R = a^2 omega rho/eta``).  Arguments as :func:`asymptotic_velocity`.
    """
    s_a, s_b = effective_densities(sigma_a, sigma_b, variant)
    xi = np.asarray(xi, dtype=float)
    ratio2 = (np.asarray(eps, dtype=float) / np.asarray(delta, dtype=float)) ** 2
    return xi**2 * (s_a - xi**2 * s_b) / (3 * (1 + xi) ** 3) * ratio2 * np.asarray(R, dtype=float)


def asymptotic_high_frequency(*, xi, delta, eps, R, sigma_a=1.0, sigma_b=1.0,
                              variant="oseen-star"):
    """Leading term of ``V_as`` as ``R -> infinity`` (small viscosity or high frequency; Eq. 6.4).

    ``V_as ~ 27/4 xi^2/(1+xi) (s_a - xi^2 s_b)/(s_a + xi^3 s_b)^2 (eps/delta)^2 / R``, the
    dimensionless form of Eq. 6.4,
    ``V ~ 27/4 a b^2/(a+b) (a^2 rho_a* - b^2 rho_b*)/(a^3 rho_a* + b^3 rho_b*)^2
    eta f^2/(omega d^2)``.  Arguments as :func:`asymptotic_velocity`.
    """
    s_a, s_b = effective_densities(sigma_a, sigma_b, variant)
    xi = np.asarray(xi, dtype=float)
    ratio2 = (np.asarray(eps, dtype=float) / np.asarray(delta, dtype=float)) ** 2
    return (27 / 4 * xi**2 / (1 + xi) * (s_a - xi**2 * s_b) / (s_a + xi**3 * s_b) ** 2
            * ratio2 / np.asarray(R, dtype=float))


@dataclasses.dataclass(frozen=True)
class AsymptoticPeak:
    """Maximum over ``R`` of ``V_as``: ``R_asx`` (Eq. 6.5) and ``V_asx`` (Eq. 6.6)."""

    R_asx: np.ndarray
    V_asx: np.ndarray


def asymptotic_peak(*, xi, delta, eps=1.0, sigma_a=1.0, sigma_b=1.0,
                    variant="oseen-star") -> AsymptoticPeak:
    """``R_asx = 9/2 (1+xi)/(s_a + xi^3 s_b)`` (Eq. 6.5) and
    ``V_asx = 3 xi^2/(4 (1+xi)^2) (s_a - xi^2 s_b)/(s_a + xi^3 s_b) (eps/delta)^2`` (Eq. 6.6).

    With the default ``eps = 1``, ``V_asx`` is per ``eps^2``.  ``s = sigma*`` or bare ``sigma``
    (Hubert), see :func:`effective_densities`.
    """
    s_a, s_b = effective_densities(sigma_a, sigma_b, variant)
    xi = np.asarray(xi, dtype=float)
    ratio2 = (np.asarray(eps, dtype=float) / np.asarray(delta, dtype=float)) ** 2
    mass = s_a + xi**3 * s_b
    return AsymptoticPeak(
        R_asx=4.5 * (1 + xi) / mass,
        V_asx=3 * xi**2 / (4 * (1 + xi) ** 2) * (s_a - xi**2 * s_b) / mass * ratio2,
    )


def optimal_asymptotic_ratio() -> float:
    """``xi_asx``: the root in ``(0, 1)`` of ``xi^4 - 3 xi^3 + 2 xi^2 - 4 xi + 2`` (Sec. VI).

    For ``sigma_a = sigma_b`` the densities drop out of Eq. 6.6, ``V_asx ∝
    xi^2 (1 - xi)/((1 + xi)(1 + xi^3))``, and its stationarity condition is this quartic
    (tests check that the root is the numerical maximizer, :func:`asymptotic_optimum`).
    """
    roots = np.roots([1.0, -3.0, 2.0, -4.0, 2.0])
    real = roots[np.abs(roots.imag) < 1e-12].real
    return float(real[(real > 0) & (real < 1)][0])


def asymptotic_optimum(sigma_a=1.0, sigma_b=1.0, variant="oseen-star", xtol=1e-12):
    """Numerical maximizer ``xi`` of ``V_asx`` (Eq. 6.6) on ``(0, 1)``, and ``V_asx delta^2/eps^2``.

    For ``sigma_a = sigma_b`` this is :func:`optimal_asymptotic_ratio`; for unequal densities
    the quartic does not apply and only this search does.
    """
    shape = np.broadcast(np.asarray(sigma_a), np.asarray(sigma_b)).shape

    def peak(xi):
        return asymptotic_peak(xi=xi, delta=1.0, sigma_a=sigma_a, sigma_b=sigma_b,
                               variant=variant).V_asx

    return maximize(peak, np.full(shape, 1e-6), np.ones(shape), grid=40, xtol=xtol)


@dataclasses.dataclass(frozen=True)
class SmallAmplitudePeak:
    """``V_2 = A2 eps^2 R/(B0 + C0 R^2)`` (Eqs. 6.7-6.9) and its maximum over ``R`` (Eq. 6.10).

    ``A2`` and ``V_2x`` are per ``eps^2``; ``z0_0``, ``m0_0`` are Eqs. 6.11, 6.12.
    """

    A2: np.ndarray
    B0: np.ndarray
    C0: np.ndarray
    R_2x: np.ndarray
    V_2x: np.ndarray
    z0_0: np.ndarray
    m0_0: np.ndarray


def _closed_form_A2(xi, delta, s_a, s_b, dipole, printed):
    """``A2/eps^2`` from Eqs. 6.13-6.16 (``r_b`` corrected unless ``printed``)."""
    X = 576 * PI**3 * delta * xi**2 * (2 * delta - 3) * (2 * delta - 3 * xi) / (
        4 * delta**2 - 9 * xi) ** 3  # Eq. 6.14
    if not dipole:  # Eq. 6.13
        return X * ((2 * delta - 3) * s_a - (2 * delta - 3 * xi) * xi**2 * s_b)
    t3 = delta**6 - xi**3
    r_a = 2 * (2 * delta - 3) * t3
    # docs/errata.md eq-6.16: Eq. 6.16 prints (xi^2 - delta^2); (xi - delta^2) is right.
    factor = (xi**2 - delta**2) if printed else (xi - delta**2)
    r_b = 2 * xi**2 * factor * (2 * delta - 3 * xi) * (delta**4 + delta**2 * xi + xi**2)
    r_0 = 3 * xi**2 * (1 - xi) * (2 * delta**4 - 3 * xi + 2 * delta * xi - 3 * xi**2
                                  + 2 * delta * xi**2 - 3 * xi**3)
    return X / (2 * t3) * (r_a * s_a + r_b * s_b + r_0)  # Eq. 6.15


def small_amplitude_peak(*, xi, delta, sigma_a=1.0, sigma_b=1.0, model="oseen-dipole",
                         route="general") -> SmallAmplitudePeak:
    """``A2, B0, C0`` (Eqs. 6.8, 6.9) and the peak ``R_2x, V_2x`` (Eq. 6.10) at any ``delta``.

    Parameters
    ----------
    xi, delta : array_like
        ``b/a``, ``d/a`` with ``delta > 1 + xi``.
    sigma_a, sigma_b : array_like
        ``rho_a/rho``, ``rho_b/rho``.
    model : str or OseenModel
        One of the paper's models; ``oseen`` (bare masses) is Oseen* with ``sigma*``
        replaced by ``sigma``.
    route : str
        ``"general"``: Eq. 6.8 with the Sec. V coefficients, corrected (errata ``eq-6.8``);
        ``"closed-form"``: Eqs. 6.11-6.16, corrected (errata ``eq-6.16``);
        ``"printed-general"``, ``"printed-closed-form"``: the formulas exactly as printed.

    Returns
    -------
    SmallAmplitudePeak
        ``R_2x = z0_0/m0_0``, ``V_2x = A2/(2 z0_0^2 m0_0)`` per ``eps^2``.

    Notes
    -----
    Corrections (both found numerically; see tests/test_asymptotics.py):

    * Eq. 6.8 prints ``(sigma_a* - 2 xi^3 sigma_b*)``; the expansion of Eq. 4.3 gives
      ``(sigma_a* - xi^3 sigma_b*)``, which also reproduces Eq. 6.1 and the published
      ``V_2x = 0.002194 eps^2`` (docs/errata.md, entry ``eq-6.8``).
    * Eq. 6.16 prints ``r_b = 2 xi^2 (xi^2 - delta^2)(...)``; ``(xi - delta^2)`` makes
      Eq. 6.15 equal to the corrected Eq. 6.8 identically (docs/errata.md, entry
      ``eq-6.16``).

    ``A2, B0, C0`` are normalized as Eqs. 6.8, 6.9 (``B0 = z0_0^3``), half of the
    :class:`~twosphere_cli.solvers.ScalingForm` coefficients at ``eps -> 0``.
    """
    model = paper_model(model, "the small-amplitude closed forms of Sec. VI")
    if route not in ROUTES:
        raise ParameterError(f"route = {route!r} is not known; allowed: {', '.join(ROUTES)}")
    xi, delta = np.broadcast_arrays(np.asarray(xi, dtype=float), np.asarray(delta, dtype=float))
    c = expansion_coefficients(xi, delta)
    s_a, s_b = effective_densities(sigma_a, sigma_b, model)
    mu_a, mu_b = mass_coefficients(xi, sigma_a, sigma_b, model)
    dipole = model.dipole
    m0_0 = mu_a + mu_b + (c.m0i_0 if dipole else 0.0)  # Eq. 6.12
    z0_0 = c.z0_0  # Eq. 6.11 = Eq. 5.3 at a = 1
    if route in ("general", "printed-general"):
        weight = 2.0 if route == "printed-general" else 1.0  # errata eq-6.8
        j1sm_1 = c.j1sm_1 if dipole else 0.0
        A2 = c.z1s_1 / 6 * (2 * PI * z0_0 * (s_a - weight * xi**3 * s_b)
                            - 3 * z0_0 * j1sm_1 - 3 * m0_0 * c.j1c_1)  # Eq. 6.8
    else:
        A2 = _closed_form_A2(xi, delta, s_a, s_b, dipole, route == "printed-closed-form")
    B0 = z0_0**3  # Eq. 6.9
    C0 = m0_0**2 * z0_0
    return SmallAmplitudePeak(A2=A2, B0=B0, C0=C0, R_2x=z0_0 / m0_0,
                              V_2x=A2 / (2 * z0_0**2 * m0_0), z0_0=z0_0, m0_0=m0_0)


def small_amplitude_velocity(*, xi, delta, eps, R, sigma_a=1.0, sigma_b=1.0,
                             model="oseen-dipole"):
    """``V_2 = A2 R/(B0 + C0 R^2)`` (Eq. 6.7), the velocity to order ``eps^2`` at any ``delta``.

    ``A2`` from the corrected Eq. 6.8 (:func:`small_amplitude_peak`, ``route="general"``),
    times ``eps^2``.  Equal to ``v2 eps^2`` of Sec. V (Eq. 5.1) and exact at this order.
    """
    p = small_amplitude_peak(xi=xi, delta=delta, sigma_a=sigma_a, sigma_b=sigma_b, model=model)
    return rational_peak(p.A2 * np.asarray(eps, dtype=float) ** 2, p.B0, p.C0, R)


@dataclasses.dataclass(frozen=True)
class SmallAmplitudeOptimum:
    """Optimum over ``xi`` of ``V_2x`` at given ``delta`` (Figs. 3, 4).

    ``xi_x`` maximizes ``|V_2x|`` on ``0 < xi < 1``; ``R_2xx = R_2x(xi_x)``;
    ``V_2xx`` is per ``eps^2`` (signed); ``status`` the optimizer's
    (:class:`~twosphere_cli.solvers.Status`: ``AT_EDGE``, ``NO_EXTREMUM``,
    ``NON_FINITE_OUTPUT``).
    """

    xi_x: np.ndarray
    R_2xx: np.ndarray
    V_2xx: np.ndarray
    status: np.ndarray


def optimize_small_amplitude(delta, *, sigma_a=1.0, sigma_b=1.0, model="oseen-dipole",
                             grid=40, xtol=1e-9) -> SmallAmplitudeOptimum:
    """``xi_x(delta)`` and ``V_2xx(delta)``, the small-amplitude optimum (Sec. VI, Figs. 3, 4).

    Vectorized scan and scipy's bracketed search
    (:func:`~twosphere_cli.studies.optimize.search_extremum`) of ``|V_2x|`` (Eq. 6.10,
    corrected Eq. 6.8) over ``xi`` in ``(0, min(1, delta - 1))``, the
    interval of the paper.  At large ``delta``, ``xi_x -> 0.549`` and
    ``V_2xx delta^2 -> 0.05647`` (Eq. 6.6).

    Parameters
    ----------
    delta : array_like
        ``d/a > 1``.
    sigma_a, sigma_b : array_like
    model : str or OseenModel
        One of the paper's models.
    grid, xtol : int, float
        Coarse scan points and the tolerance of ``xi_x``
        (:func:`~twosphere_cli.studies.optimize.search_extremum`).

    Notes
    -----
    The approach to the asymptote is slow, ``O(1/delta)``: ``V_2xx delta^2`` is 0.0281 at
    ``delta = 3.5`` (half of 0.05647, as the paper's own Hubert values ``V_2x = 0.002194``
    against ``V_asx = 0.00444`` show), 0.0459 at 10 and 0.0554 at 100.  The paper's remark
    that the Fig. 4 curves "nearly coincide" with ``0.05647/delta^2`` holds only at large
    ``delta`` (or on a logarithmic scale); docs/errata.md, entry ``fig4-approach``.
    """
    delta = np.asarray(delta, dtype=float)
    shape = np.broadcast(delta, np.asarray(sigma_a), np.asarray(sigma_b)).shape
    delta = np.broadcast_to(delta, shape)
    lo = np.full(shape, 1e-4)
    hi = np.minimum(1.0, (delta - 1) * (1 - 1e-9))

    flat = {k: np.broadcast_to(np.asarray(v, dtype=float), shape).ravel()
            for k, v in (("delta", delta), ("sigma_a", sigma_a), ("sigma_b", sigma_b))}

    def peak(xi, index):
        return small_amplitude_peak(xi=xi, **{k: v[index] for k, v in flat.items()},
                                    model=model)

    with np.errstate(all="ignore"):  # overflow (delta ~ 1e50 and beyond) goes to the status
        found = search_extremum(lambda xi, index: np.abs(peak(xi, index).V_2x), lo.ravel(),
                                hi.ravel(), grid=grid, xtol=xtol)
        xi_x = found.x.ravel()
        best = peak(np.where(np.isfinite(xi_x), xi_x, 0.5), np.arange(xi_x.size))
    status = found.status.ravel().copy()
    R_2xx = np.where(np.isfinite(xi_x), best.R_2x, np.nan)
    V_2xx = np.where(np.isfinite(xi_x), best.V_2x, np.where(status & int(Status.NO_EXTREMUM),
                                                             0.0, np.nan))
    status = flag_non_finite(status, R_2xx, V_2xx)
    return SmallAmplitudeOptimum(xi_x=xi_x.reshape(shape), R_2xx=R_2xx.reshape(shape),
                                 V_2xx=V_2xx.reshape(shape), status=status.reshape(shape))


def small_amplitude_optimum_table(delta, *, sigma_a=1.0, sigma_b=1.0,
                                  models=("oseen-dipole", "oseen-star")) -> pd.DataFrame:
    """Figs. 3, 4 data in long format: one row per ``(delta, model)``.

    Columns ``delta, model, xi_x, R_2xx, V_2xx_per_eps2`` (:func:`optimize_small_amplitude`),
    and the asymptotic references ``xi_asx`` (the maximizer of Eq. 6.6; the quartic's root
    0.549 for ``sigma_a = sigma_b``) and ``V_asxx_per_eps2`` (``V_asx`` at ``xi_asx`` per
    ``eps^2``, i.e. ``0.05647/delta^2`` for equal densities), ``status`` and ``note`` (the
    optimizer's).  ``sigma_a, sigma_b`` are scalars.
    """
    delta = np.atleast_1d(np.asarray(delta, dtype=float))
    xi_asx, v_asxx = asymptotic_optimum(float(sigma_a), float(sigma_b))
    frames = []
    for model in models:
        best = optimize_small_amplitude(delta, sigma_a=sigma_a, sigma_b=sigma_b, model=model)
        with np.errstate(all="ignore"):
            reference = float(v_asxx) / delta**2
        frames.append(pd.DataFrame({
            "delta": delta, "model": paper_model(model).name, "xi_x": best.xi_x,
            "R_2xx": best.R_2xx, "V_2xx_per_eps2": best.V_2xx, "xi_asx": float(xi_asx),
            "V_asxx_per_eps2": reference, "status": best.status,
        }))
    table = pd.concat(frames, ignore_index=True)
    table["note"] = status_notes(table["status"].to_numpy())
    return table
