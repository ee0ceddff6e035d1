"""Sec. III and SPEC section 3: the three methods against each other, time-stepping and the paper."""

from __future__ import annotations

import numpy as np
import pytest

import twosphere_cli as ts
from tests.conftest import swimmer_spread
from twosphere_cli.params import MODELS, Swimmer
from twosphere_cli.physics.moments import closed_form_moments, sample_coefficients
from twosphere_cli.solvers import METHODS, solve
from twosphere_cli.solvers.first_harmonic import first_harmonic_coefficients
from twosphere_cli.solvers.time_stepping import time_stepping_velocity
from twosphere_cli.studies.optimize import maximize_over_R

CASE_1 = dict(xi=0.5, delta=3.5, eps=2.0, R=3.117, sigma_a=1.0, sigma_b=1.0)


def rounds_to(value, printed: str) -> bool:
    """True when ``value`` rounds to the printed decimal ``printed`` (all its digits)."""
    decimals = len(printed.split(".")[1]) if "." in printed else 0
    return round(float(value), decimals) == float(printed)


# ----------------------------------------------------------------------------- SPEC 3 checks
def test_spec_reference_values():
    """SPEC section 3: V^(1) = 0.0088452, harmonics(1) = 0.0089927, exact = 0.0085855."""
    assert rounds_to(ts.velocity(**CASE_1), "0.0088452")
    assert rounds_to(ts.velocity(**CASE_1, method="harmonics", harmonics=1), "0.0089927")
    assert rounds_to(ts.velocity(**CASE_1, method="harmonics", harmonics=12), "0.0085855")
    assert rounds_to(ts.velocity(**CASE_1, method="exact"), "0.0085855")


# ----------------------------------------------------------------------------- Sec. VII
SEC7 = [
    # (groups, V_x^(1), R_x^(1), exact max V or None)
    (dict(xi=0.5, delta=3.5, eps=2.0, sigma_a=1.0, sigma_b=1.0), "0.00885", "3.117", "0.00859"),
    (dict(xi=0.5, delta=3.5, eps=2.0, sigma_a=1.0, sigma_b=0.0), "0.0133", "3.371", "0.0131"),
    # third case with the densities of SPEC 5.3
    (dict(xi=1.0, delta=3.5, eps=1.5, sigma_a=1.0, sigma_b=0.0), "0.0141", "3.270", "0.0144"),
    (dict(xi=0.5, delta=3.5, eps=1.5, sigma_a=1.0, sigma_b=1.0), "0.00513", "3.129", None),
]


@pytest.mark.parametrize("groups, V_x, R_x, V_exact", SEC7)
def test_section_vii_cases(groups, V_x, R_x, V_exact):
    first = maximize_over_R(**groups)
    assert rounds_to(first.V_x, V_x), float(first.V_x)
    assert rounds_to(first.R_x, R_x), float(first.R_x)
    # V_x^(1) is the maximum of the R-curve: V^(1)(R_x) equals it
    assert ts.velocity(**groups, R=float(first.R_x)) == pytest.approx(float(first.V_x), rel=1e-12)
    if V_exact is not None:
        exact = maximize_over_R(**groups, method="exact")
        assert rounds_to(exact.V_x, V_exact), float(exact.V_x)
        R = float(exact.R_x) * np.array([0.9, 1.1])
        assert np.all(ts.velocity(**groups, R=R, method="exact") < float(exact.V_x))


# ----------------------------------------------------------------------------- cross-checks
@pytest.mark.parametrize("model", MODELS)
def test_exact_agrees_with_harmonics_16(model):
    rng = np.random.default_rng(5)
    n = 200
    xi = rng.uniform(0.2, 3.0, n)
    gap = rng.uniform(0.8, 4.0, n)
    groups = dict(xi=xi, delta=1 + xi + gap, eps=rng.uniform(0.0, 0.9, n) * gap,
                  R=10 ** rng.uniform(-1.5, 1.5, n), sigma_a=rng.uniform(0.2, 3, n),
                  sigma_b=rng.uniform(0.2, 3, n))
    exact = ts.velocity(**groups, model=model, method="exact")
    harmonic = ts.velocity(**groups, model=model, method="harmonics", harmonics=16)
    # relative to |V|, floored at the size of the velocity oscillation (V can cross zero)
    amplitude = np.abs(ts.solution(**groups, model=model, method="exact").U1c) + np.abs(exact)
    assert np.max(np.abs(exact - harmonic) / np.maximum(np.abs(exact), 1e-3 * amplitude)) < 1e-9


def test_exact_near_contact_agrees_with_high_order_harmonics():
    groups = dict(xi=0.5, delta=3.5, eps=2.0, R=np.array([0.1, 3.117, 30.0]))
    exact = ts.velocity(**groups, method="exact")
    np.testing.assert_allclose(ts.velocity(**groups, method="harmonics", harmonics=16), exact, rtol=1e-9)
    np.testing.assert_allclose(ts.velocity(**groups, method="harmonics", harmonics=28), exact, rtol=1e-12)


@pytest.mark.parametrize("model, groups", [
    ("oseen-dipole", CASE_1),
    ("oseen", dict(xi=0.7, delta=3.0, eps=1.3, R=0.4, sigma_a=2.0, sigma_b=0.3)),
    ("oseen-star", dict(xi=2.5, delta=5.0, eps=0.8, R=12.0, sigma_a=0.5, sigma_b=1.5)),
])
@pytest.mark.parametrize("strategy", ["shooting", "transient"])
def test_exact_agrees_with_time_stepping(model, groups, strategy):
    """Independent treatment of Eq. 2.5: solve_ivp with tight tolerances."""
    swimmer = Swimmer.from_groups(**groups)
    reference = time_stepping_velocity(swimmer, model, strategy=strategy, rtol=1e-11)
    assert float(solve(swimmer, model, "exact").V) == pytest.approx(reference, rel=1e-7)


def test_first_harmonic_is_the_three_by_three_system(spread):
    """Eq. 3.5 and our U_1c, U_1s equal a direct linear solve of Eq. 3.3 (corrected, SPEC 5.7)."""
    m = closed_form_moments(spread, "oseen-dipole")
    w = spread.omega
    zeros = np.zeros_like(m.Z0)
    matrix = np.stack([
        np.stack([2 * m.Z0, zeros, m.Z1s], -1),
        np.stack([w * m.M1s, m.Z0, w * m.M0], -1),
        np.stack([m.Z1s, -w * m.M0, m.Z0], -1),
    ], -2)
    rhs = np.stack([zeros, m.I1c, m.I1s], -1)
    direct = np.linalg.solve(matrix, rhs[..., None])[..., 0]
    ours = np.stack(first_harmonic_coefficients(m, w), -1)
    np.testing.assert_allclose(ours, direct, rtol=1e-10, atol=1e-14 * np.max(np.abs(direct)))
    # and Eq. 3.5 as printed
    printed = -m.Z1s * (m.Z0 * m.I1s + w * m.M0 * m.I1c) / (
        2 * m.Z0**3 - m.Z0 * m.Z1s**2 + 2 * w**2 * m.M0**2 * m.Z0 - w**2 * m.M0 * m.M1s * m.Z1s)
    np.testing.assert_allclose(ours[..., 0], printed, rtol=1e-12)


@pytest.mark.parametrize("model", MODELS)
def test_first_harmonic_closed_form_equals_quadrature_route(spread, model):
    closed = solve(spread, model, "first-harmonic").V
    numeric = solve(spread, model, "first-harmonic", moments="quadrature", samples=512).V
    np.testing.assert_allclose(closed, numeric, rtol=1e-9, atol=1e-13)


def test_eq_4_3_matches_dimensional_solution(spread):
    """Eq. 4.3 in the paper's scaled moments gives the same V^(1) as the dimensional route."""
    from twosphere_cli.physics.moments import scaled_moments

    g = spread.groups()
    s = scaled_moments(g["xi"], g["delta"], g["eps"])
    xi, eps, R, sa, sb = g["xi"], g["eps"], g["R"], g["sigma_a"], g["sigma_b"]
    m0 = 2 * np.pi / 3 * ((1 + 2 * sa) + xi**3 * (1 + 2 * sb)) + s.m0i
    V = s.z1s / 3 * (np.pi * eps * s.z0 * (1 - xi**3 + 2 * sa - 2 * xi**3 * sb)
                     - 3 * s.z0 * s.j1sm - 3 * m0 * s.j1cf) * R / (
        s.z0 * (2 * s.z0**2 - s.z1s**2) + m0 * (2 * m0 * s.z0 - s.m1s * s.z1s) * R**2)
    np.testing.assert_allclose(solve(spread, "oseen-dipole").V, V, rtol=1e-11, atol=1e-15)


@pytest.mark.parametrize("method", ["harmonics", "exact"])
@pytest.mark.parametrize("model", MODELS)
def test_solution_satisfies_equation_of_motion(method, model):
    """Residual of Eq. 2.5 for the returned U(t), on a grid finer than the solver's."""
    swimmer = swimmer_spread(11, n=12, near_contact=False)
    result = solve(swimmer, model, method, harmonics=24)
    samples = 512
    friction, mass, drive = sample_coefficients(swimmer, model, samples)
    tau = 2 * np.pi * np.arange(samples) / samples
    velocities = np.stack([
        result.swim_velocity(tau / float(w))[i] for i, w in enumerate(swimmer.omega)
    ])
    momentum = mass * velocities
    c = np.fft.rfft(momentum, axis=-1)
    derivative = np.fft.irfft(1j * np.arange(c.shape[-1]) * c, n=samples, axis=-1)
    residual = swimmer.omega[..., None] * derivative + friction * velocities - drive
    scale = np.max(np.abs(drive), axis=-1)
    assert np.max(np.max(np.abs(residual), axis=-1) / scale) < 1e-8


def test_first_harmonic_coefficients_are_exposed():
    result = ts.solution(**CASE_1)
    U0, U1c, U1s = first_harmonic_coefficients(result.moments, result.swimmer.omega)
    assert float(result.U0) == pytest.approx(float(U0))
    assert float(result.U1c) == pytest.approx(float(U1c))
    assert float(result.U1s) == pytest.approx(float(U1s))
    # U_sw(t) of the result is U0 + U1c cos + U1s sin
    t = np.linspace(0, 2 * np.pi, 7)
    np.testing.assert_allclose(result.swim_velocity(t), U0 + U1c * np.cos(t) + U1s * np.sin(t))


# ----------------------------------------------------------------------------- special cases
@pytest.mark.parametrize("method", list(METHODS))
@pytest.mark.parametrize("model", MODELS)
def test_zero_amplitude_gives_exactly_zero(method, model):
    V = ts.velocity(xi=0.5, delta=3.5, eps=0.0, R=2.0, model=model, method=method)
    assert V == 0.0 and not np.signbit(V)


@pytest.mark.parametrize("method", list(METHODS))
@pytest.mark.parametrize("model", MODELS)
def test_equal_spheres_do_not_swim(method, model):
    V = ts.velocity(xi=1.0, delta=3.0, eps=0.9, R=[0.3, 3.0], sigma_a=0.7, sigma_b=0.7,
                    model=model, method=method)
    assert np.max(np.abs(V)) < 1e-14


def test_harmonics_converge_exponentially():
    errors = [abs(ts.velocity(**CASE_1, method="harmonics", harmonics=N)
                  - ts.velocity(**CASE_1, method="exact")) for N in (4, 8, 12, 16)]
    assert all(later < earlier / 10 for earlier, later in zip(errors, errors[1:]))


def test_error_estimates_bound_the_error():
    exact = ts.solution(**CASE_1, method="exact")
    assert float(exact.error_estimate) < 1e-12
    truth = float(exact.V)
    for N in (4, 8, 12):
        result = ts.solution(**CASE_1, method="harmonics", harmonics=N)
        assert abs(float(result.V) - truth) <= float(result.error_estimate)
    assert np.isnan(ts.solution(**CASE_1).error_estimate)


def test_oseen_star_maximum_is_independent_of_density():
    """Sec. VII, Eq. 7.1: in the Oseen* model with rho_a = rho_b, V_x^(1) does not depend on
    the density (and so neither does xi_x)."""
    sigma = np.array([0.0, 0.5, 1.0, 8.0])
    peak = maximize_over_R(xi=0.6, delta=3.5, eps=1.5, sigma_a=sigma, sigma_b=sigma, model="oseen-star")
    np.testing.assert_allclose(peak.V_x, peak.V_x[0], rtol=1e-12)
    assert np.ptp(peak.R_x) > 1


def test_massless_oseen_swimmer_obeys_scallop_theorem():
    """No inertia (bare Oseen, massless spheres): U = I/Z and the mean vanishes."""
    for method in METHODS:
        V = ts.velocity(xi=0.5, delta=3.5, eps=1.5, R=2.0, sigma_a=0.0, sigma_b=0.0,
                        model="oseen", method=method)
        assert abs(V) < 1e-15
