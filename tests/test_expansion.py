"""Sec. V: amplitude expansion of the moments and of V^(1), against independent numerics.

The reference for every coefficient is a polynomial fit in eps of the *quadrature* moments
(sampling Z(t), M(t), I(t) of Eqs. 2.9-2.14 directly), never a re-typed formula.
"""

from __future__ import annotations

import numpy as np
import pytest

from tests.extension_model import RETARDED
from tests.moment_reference import ROOTS
from twosphere_cli.physics.parameters import Swimmer
from twosphere_cli.physics.models import OSEEN_DIPOLE, get_model
from twosphere_cli.physics.moments import quadrature_moments
from twosphere_cli.published import published_value, rounds_to_printed
from twosphere_cli.solvers import solve
from twosphere_cli.studies import expansion

# (a, b, d): a = 1 cases and the Hubert swimmer a = 8, b = 5, d = 28 (dimensional, a != 1).
GEOMETRIES = [(1.0, 0.5, 3.5), (8.0, 5.0, 28.0), (1.0, 1.7, 4.1), (2.5, 0.75, 6.0)]
#: The Fig. 2 swimmer, the parameters of the published v2 (id sec5-v2-fig2).
FIG2 = published_value("sec5-v2-fig2").parameters()
MODELS = ("oseen-dipole", "oseen-star", "oseen")


def numerical_expansion(a, b, d):
    """Taylor coefficients in eps = f/a of the scaled quadrature moments (Eq. 4.1).

    Least-squares polynomial in eps^2 (degree 10, 24 amplitudes up to 0.6 of the gap) of the
    even moments and of the odd moments divided by eps; its error is ~1e-10.
    """
    eps = np.linspace(0.05, 0.6, 24) * (d - a - b) / a
    f = eps * a
    swimmer = Swimmer.from_units(a=a, b=b, d=d, f=f, eta=1.0, rho=1.0, rho_a=0.0, rho_b=0.0,
                                 omega=1.0)
    q = quadrature_moments(swimmer, get_model("oseen-dipole"), samples=256)
    m1, m2 = OSEEN_DIPOLE.sphere_masses(swimmer)
    scaled = dict(  # Eq. 4.1 with eta = rho = omega = 1
        z0=(q.Z0 / a, False), z1s=(q.Z1s / a, True), m0i=((q.M0 - m1 - m2) / a**3, False),
        m1s=(q.M1s / a**3, True), j1c=(q.I1c / a**2, True),
        j1sm=((q.I1s + 0.5 * f * (m1 - m2)) / a**4, True),
    )
    out = {}
    for name, (values, odd) in scaled.items():
        c = np.polynomial.polynomial.polyfit(eps**2, values / eps if odd else values, 10)
        low, high = ("_1", "_3") if odd else ("_0", "_2")
        out[name + low], out[name + high] = c[0], c[1]
    return out


@pytest.mark.parametrize("a, b, d", GEOMETRIES)
def test_coefficients_match_quadrature_expansion(a, b, d):
    """Every Sec. V coefficient (Eqs. 5.3-5.19) to 1e-6, also for dimensional swimmers
    (a = 8, 2.5): the quadrature moments of those, scaled by Eq. 4.1, have the same
    expansion.  (This checks the scaling, not the powers of a in the printed formulas: the
    closed forms take xi and delta only, typed at a = 1; by dimension counting every
    printed term is homogeneous of degree 0 in the lengths.)"""
    numeric = numerical_expansion(a, b, d)
    closed = expansion.expansion_coefficients(b / a, d / a)
    for name, value in numeric.items():
        np.testing.assert_allclose(getattr(closed, name), value, rtol=1e-6, err_msg=name)


def test_coefficients_vectorize():
    xi = np.array([0.3, 0.625, 1.4])[:, None]
    delta = np.array([3.0, 3.5, 8.0])
    c = expansion.expansion_coefficients(xi, delta)
    assert c.z1s_3.shape == (3, 3)
    single = expansion.expansion_coefficients(0.625, 8.0)
    assert c.m1s_3[1, 2] == pytest.approx(single.m1s_3, rel=1e-14)


def test_mu_root_sums():
    """Eqs. 5.13, 5.15: the root sums against their closed forms (used by m1s_1, m1s_3).

    mu_2, mu_3, mu_4 agree as printed; the printed sum for mu_1 is the *negative* of its
    closed form.  The closed form is the right one (it reproduces the quadrature m1s_1 in
    the test above), so Eq. 5.13's first sum lacks a minus sign.
    """
    a, b, d = 8.0, 5.0, 28.0
    alpha, beta = np.sqrt(a), np.sqrt(b)
    sign = (-1.0) ** np.arange(1, 7)
    base = d - sign * ROOTS**2 * alpha * beta
    sums = [np.sum(1 / (ROOTS * base**2)), np.sum(sign / (ROOTS * base**2)),
            0.75 * np.sum(-1 / (ROOTS * base**4)), 0.75 * np.sum(sign / (ROOTS * base**4))]
    t3 = d**6 - a**3 * b**3
    closed = [
        -36 * d**5 * (alpha * beta) ** 5 / t3**2,
        18 * d**2 * a * b * (d**6 + a**3 * b**3) / t3**2,
        -18 * d**3 * alpha * beta * a**2 * b**2 * (14 * d**12 + 35 * d**6 * a**3 * b**3
                                                    + 5 * a**6 * b**6) / t3**4,
        4.5 * a * b * (10 * d**18 + 125 * d**12 * a**3 * b**3 + 80 * d**6 * a**6 * b**6
                       + a**9 * b**9) / t3**4,
    ]
    np.testing.assert_allclose(-sums[0].real, closed[0], rtol=1e-12)  # misprinted sign
    np.testing.assert_allclose([s.real for s in sums[1:]], closed[1:], rtol=1e-12)
    # The closed forms feed m1s_1 (Eq. 5.12); compare with quadrature in the same units.
    m1s_1 = np.pi / (3 * a**2) * alpha * beta * ((alpha**6 + beta**6) * closed[0]
                                                 + 2 * alpha**3 * beta**3 * closed[1])
    assert m1s_1 == pytest.approx(numerical_expansion(a, b, d)["m1s_1"], rel=1e-6)


def first_harmonic(eps, model, **groups):
    swimmer = Swimmer.from_groups(eps=eps, **groups)
    return solve(swimmer, model, "first-harmonic").V


def test_published_v2_fig2():
    """Sec. V: V^(1) = 0.00201 eps^2 + O(eps^4) (Fig. 2 case, Oseen-Dipole; sec5-v2-fig2)."""
    v2 = expansion.velocity_expansion(model="oseen-dipole", **FIG2).v2
    assert rounds_to_printed(v2, published_value("sec5-v2-fig2").printed)
    # Independently: Richardson extrapolation of V^(1)/eps^2 (error O(eps^2)).
    eps = np.array([0.02, 0.01])
    ratio = first_harmonic(eps, "oseen-dipole", **FIG2) / eps**2
    assert (4 * ratio[1] - ratio[0]) / 3 == pytest.approx(float(v2), rel=1e-8)


@pytest.mark.parametrize("model", MODELS)
@pytest.mark.parametrize("groups", [FIG2, dict(xi=0.625, delta=3.5, R=0.7, sigma_a=8.0,
                                               sigma_b=8.0),
                                    dict(xi=1.6, delta=4.0, R=5.0, sigma_a=0.2, sigma_b=1.5)])
def test_expansion_residual_is_order_eps6(model, groups):
    """V^(1) - v2 eps^2 - v4 eps^4 and V^(1) - expanded_velocity both scale as eps^6."""
    e = expansion.velocity_expansion(model=model, **groups)
    eps = np.array([0.16, 0.08, 0.04])
    V1 = first_harmonic(eps, model, **groups)
    for approx in (e.v2 * eps**2 + e.v4 * eps**4,
                   expansion.expanded_velocity(eps, model=model, **groups)):
        slopes = np.diff(np.log(np.abs(V1 - approx))) / np.diff(np.log(eps))
        np.testing.assert_allclose(slopes, 6.0, atol=0.05)
    # v4 itself: Richardson extrapolation of (V^(1) - v2 eps^2)/eps^4.
    r = (V1 - e.v2 * eps**2) / eps**4
    assert (4 * r[2] - r[1]) / 3 == pytest.approx(float(e.v4), rel=1e-5)


def test_expanded_coefficients_match_solver_scaling():
    """B0, C0, A2 are the eps -> 0 limits of the solver's scaling form, halved (Eq. 6.9)."""
    e = expansion.velocity_expansion(model="oseen-dipole", **FIG2)
    eps = 1e-4
    scaling = solve(Swimmer.from_groups(eps=eps, **FIG2), "oseen-dipole").scaling
    assert scaling.B / 2 == pytest.approx(e.B0 + e.B2 * eps**2, rel=1e-12)
    assert scaling.C / 2 == pytest.approx(e.C0 + e.C2 * eps**2, rel=1e-12)
    assert scaling.A / 2 / eps**2 == pytest.approx(e.A2 + e.A4 * eps**2, rel=1e-9)


def test_expansion_table():
    eps = np.array([0.0, 0.5, 1.0, 2.0])
    table = expansion.expansion_table(model="oseen-dipole", eps=eps, **FIG2)
    assert list(table.columns) == ["eps", "V1", "V1_expanded", "V_eps2", "V_eps4", "V_exact",
                                   "status", "note"]
    assert len(table) == 4 and not table.isna().any().any()
    assert (table.status == 0).all() and (table.note == "").all()
    assert np.all(table.iloc[0, 1:6] == 0.0)
    exact = solve(Swimmer.from_groups(eps=eps, **FIG2), "oseen-dipole", "exact").V
    np.testing.assert_allclose(table.V_exact, exact, rtol=1e-12)
    # Small eps: the expansion is close to V^(1); at touching (eps = 2) the exact V lies
    # below V^(1), as in the paper's Sec. VII.
    row = table.set_index("eps").loc[0.5]
    assert row.V1_expanded == pytest.approx(row.V1, rel=1e-3)
    assert table.V_exact.iloc[-1] < table.V1.iloc[-1]


def test_expansion_is_refused_for_a_model_that_is_not_the_papers():
    with pytest.raises(ValueError, match="retarded-test"):
        expansion.velocity_expansion(model=RETARDED, **FIG2)
    with pytest.raises(ValueError, match="retarded-test"):
        expansion.expansion_table(model=RETARDED, eps=[0.5], **FIG2)


def test_expansion_at_huge_R_does_not_overflow():
    """R = 1e300: V^(1) and its expansion are ~1e-302 (the A/(C R) tail), finite."""
    groups = {**FIG2, "R": 1e300}
    table = expansion.expansion_table(model="oseen-dipole", eps=[0.5, 1.0], **groups)
    scaling = solve(Swimmer.from_groups(eps=np.array([0.5, 1.0]), **groups), "oseen-dipole").scaling
    np.testing.assert_allclose(table.V1, scaling.A / (scaling.C * 1e300), rtol=1e-12)
    assert np.all(np.isfinite(table[["V1", "V1_expanded", "V_eps2", "V_eps4"]].to_numpy()))
