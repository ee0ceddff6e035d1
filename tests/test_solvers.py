"""Sec. III: the three methods against each other, time-stepping and the paper.

Independent references only: time-stepping of Eq. 2.5 (solvers/time_stepping.py), harmonic
balance of high order, quadrature of the coefficient functions, the paper's printed values
(by their ids in the package data), and scipy's optimizers.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

import twosphere_cli as ts
from tests.conftest import PAPER_MODELS, swimmer_spread
from tests.extension_model import RETARDED
from twosphere_cli.physics.parameters import Swimmer
from twosphere_cli.physics.models import MODELS, OSEEN_DIPOLE, get_model
from twosphere_cli.physics.moments import phase_grid, quadrature_moments, sample_coefficients
from twosphere_cli.published import published_value, rounds_to_printed
from twosphere_cli.solvers import (METHODS, ExactPeriodic, FirstHarmonic, HarmonicBalance, Status,
                                   resolve_method, solve)
from twosphere_cli.solvers.harmonic_balance import harmonic_balance_coefficients
from twosphere_cli.solvers.periodic import modes_for, periodic_velocity
from twosphere_cli.solvers.time_stepping import time_stepping_velocity
from twosphere_cli.studies.optimize import maximize_over_R, search_reversal

#: Sec. VII, first case at its printed R_x^(1) (ids sec7-case1-Vx1, sec7-case1-Rx1).
CASE_1 = {**published_value("sec7-case1-Vx1").parameters(),
          "R": published_value("sec7-case1-Rx1").value}


def options_for(method, harmonics=8):
    return {"harmonics": harmonics} if method == "harmonics" else {}


# ----------------------------------------------------------------------------- Sec. VII
SEC7 = ["sec7-case1", "sec7-case2", "sec7-case3", "sec7-f15"]


@pytest.mark.parametrize("case", SEC7)
def test_section_vii_cases(case):
    """V_x^(1), R_x^(1) and the exact maximum as printed (Sec. VII; the third case with the
    densities of docs/errata.md ``sec7-case3``)."""
    V_x, R_x = published_value(f"{case}-Vx1"), published_value(f"{case}-Rx1")
    groups = V_x.parameters()
    first = maximize_over_R(**groups)
    assert rounds_to_printed(first.V_x, V_x.printed), float(first.V_x)
    assert rounds_to_printed(first.R_x, R_x.printed), float(first.R_x)
    # the closed form is the maximum of the R-curve: a bounded scalar search agrees
    found = minimize_scalar(lambda r: -ts.velocity(**groups, R=np.exp(r)), bounds=(-3, 5),
                            method="bounded", options={"xatol": 1e-9})
    assert np.exp(found.x) == pytest.approx(float(first.R_x), rel=1e-5)
    try:
        exact_value = published_value(f"{case}-Vx-exact")
    except KeyError:
        return
    exact = maximize_over_R(**groups, method="exact")
    assert rounds_to_printed(exact.V_x, exact_value.printed), float(exact.V_x)
    R = float(exact.R_x) * np.array([0.9, 1.1])
    assert np.all(ts.velocity(**groups, R=R, method="exact") < float(exact.V_x))


# ----------------------------------------------------------------------------- backward swimmers
def _backward_swimmers():
    """Random swimmers that swim backward (V < 0): xi > 1, and heavy small spheres."""
    rng = np.random.default_rng(12)
    points = []
    for _ in range(2):  # the larger sphere b ahead
        xi = rng.uniform(1.2, 3.0)
        gap = rng.uniform(0.8, 2.5)
        points.append(dict(xi=xi, delta=1 + xi + gap, eps=rng.uniform(0.3, 0.9) * gap,
                           sigma_a=1.0, sigma_b=1.0))
    for _ in range(2):  # a heavy small sphere b
        xi = rng.uniform(0.4, 0.7)
        gap = rng.uniform(0.8, 2.5)
        points.append(dict(xi=xi, delta=1 + xi + gap, eps=rng.uniform(0.3, 0.9) * gap,
                           sigma_a=rng.uniform(0.0, 0.5), sigma_b=rng.uniform(5.0, 9.0)))
    return points


@pytest.mark.parametrize("groups", _backward_swimmers())
def test_backward_swimmers_peak_is_the_extremum_of_the_speed(groups):
    """R_x, V_x of exact and harmonics against an independent reference: harmonic balance
    of order 24 maximized in |V| by scipy's bounded Brent search, and time-stepping of
    Eq. 2.5 at the peak."""
    def reference_speed(log_R):
        return -abs(ts.velocity(**groups, R=np.exp(log_R), method="harmonics", harmonics=24))

    guess = np.log(float(maximize_over_R(**groups).R_x))
    found = minimize_scalar(reference_speed, bounds=(guess - 3, guess + 3), method="bounded",
                            options={"xatol": 1e-8})
    R_ref = np.exp(found.x)
    V_ref = ts.velocity(**groups, R=R_ref, method="harmonics", harmonics=24)
    assert V_ref < 0
    for method, options in (("exact", {}), ("harmonics", {"harmonics": 16})):
        peak = maximize_over_R(**groups, method=method, **options)
        assert peak.status == 0
        assert float(peak.V_x) == pytest.approx(V_ref, rel=1e-6), method
        assert float(peak.R_x) == pytest.approx(R_ref, rel=2e-3), method
    swimmer = Swimmer.from_groups(R=float(peak.R_x), **groups)
    stepped = time_stepping_velocity(swimmer, "oseen-dipole", rtol=1e-11)
    assert stepped == pytest.approx(float(peak.V_x), rel=1e-6)


def test_peak_at_the_edge_is_reported():
    """A search confined to +-1 % around R_x^(1) = 3.117, which excludes the exact peak
    (~3.2), ends on the edge and says so; allowed beyond its scan it finds the peak."""
    groups = dict(xi=0.5, delta=3.5, eps=2.0, sigma_a=1.0, sigma_b=1.0)
    confined = maximize_over_R(**groups, method="exact", R_bounds=None, bracket=1.01, grid=5)
    assert confined.status & Status.AT_EDGE
    shifted = maximize_over_R(**groups, method="exact", bracket=1.01, grid=5)
    free = maximize_over_R(**groups, method="exact")
    assert shifted.status == 0 and free.status == 0
    assert float(shifted.R_x) == pytest.approx(float(free.R_x), rel=1e-4)


def test_search_extremum_on_known_functions():
    from twosphere_cli.studies.optimize import search_extremum

    lo, hi = np.zeros(3), np.ones(3)

    def magnitude(x, index):  # interior peak at 0.3; increasing; identically zero
        return np.stack([1 - (x - 0.3) ** 2, x, 0 * x])[index, np.arange(x.size)]

    found = search_extremum(magnitude, lo, hi, grid=9, xtol=1e-10)
    assert found.x[0] == pytest.approx(0.3, abs=1e-8) and found.status[0] == 0
    assert found.x[1] == pytest.approx(1.0) and found.status[1] & Status.AT_EDGE
    assert np.isnan(found.x[2]) and found.status[2] & Status.NO_EXTREMUM


@pytest.mark.parametrize("xtol", [1e-3, 1e-6, 1e-10])
def test_search_extremum_flags_the_edge_at_any_tolerance(xtol):
    """After n golden-section steps the bracket is 2 step 0.618^n wide (6e-6 step at n = 25),
    so a tolerance of 1e-6 step on the distance from the end missed every edge at n <= 25;
    a peak near, not at, the end is interior."""
    from twosphere_cli.studies.optimize import search_extremum

    def magnitude(x, index):  # rising to the right end; falling from the left end; a peak
        return np.stack([x, 2 - x, 1 - (x - 0.01) ** 2])[index, np.arange(x.size)]

    found = search_extremum(magnitude, np.zeros(3), np.ones(3), grid=9, xtol=xtol)
    assert found.status[0] & Status.AT_EDGE and found.status[1] & Status.AT_EDGE
    assert found.x[0] == 1.0 and found.x[1] == 0.0  # the limits themselves
    assert found.status[2] == 0  # near the edge, not on it
    assert found.x[2] == pytest.approx(0.01, abs=max(2 * xtol, 1e-8))


def test_search_reversal_on_known_functions():
    """Roots after a positive peak; none where the function stays positive; a root before
    the peak does not count; a triple root is found too (bisection steps)."""
    roots = np.array([1.0, 2.5, 5.9, np.nan])
    calls = []

    def value(x, index, power=1):
        calls.append(x.size)
        r = roots[index]
        return np.where(np.isnan(r), np.exp(-x**2) + 0.1, x * np.exp(-x) * (r - x) ** power)

    found = search_reversal(value, np.full(4, 0.2), 6.0, grid=21)
    np.testing.assert_allclose(found.x[:3], roots[:3], rtol=1e-9)
    assert found.status[3] == int(Status.NO_REVERSAL) and np.isnan(found.x[3])
    assert len(calls) <= 21 + 60  # the scan, the root and the peak searches
    # the peak before the root: x e^-x (r - x) is stationary at ((2 + r) - sqrt(4 + r^2))/2
    peaks = ((2 + roots[:3]) - np.sqrt(4 + roots[:3] ** 2)) / 2
    np.testing.assert_allclose(found.peak_x[:3], peaks, rtol=1e-7)
    np.testing.assert_allclose(found.peak[:3], peaks * np.exp(-peaks) * (roots[:3] - peaks),
                               rtol=1e-14)
    triple = search_reversal(lambda x, i: value(x, i, power=3), np.full(3, 0.2), 6.0, grid=21)
    np.testing.assert_allclose(triple.x, roots[:3], rtol=1e-6)
    # rising through zero before the peak is no reversal
    assert search_reversal(lambda x, i: x - 1.0, np.zeros(1), 3.0).status[0] == int(
        Status.NO_REVERSAL)


def test_search_reversal_across_a_hole_of_nan():
    """cos(x) with NaN on a hole: on the scan point before the first negative value (the
    bracket then starts at the last finite value; scipy's root search bisects first, into
    the hole) and around the root: the point is given up, NaN and NON_FINITE_OUTPUT, never
    a non-finite value taken for a root (as one used to be, and a NaN scan point gave
    x = NaN with status 0); without a hole the root is found."""
    holes = np.array([[1.45, 1.56], [1.54, 1.599], [0.0, 0.0]])

    def value(x, index):
        start, stop = holes[index].T
        return np.where((x > start) & (x < stop), np.nan, np.cos(x))

    found = search_reversal(value, np.zeros(3), 3.0, grid=31)  # scan step 0.1
    assert found.x[2] == pytest.approx(np.pi / 2, rel=1e-9) and found.status[2] == 0
    assert np.all(np.isnan(found.x[:2]))
    np.testing.assert_array_equal(found.status[:2], int(Status.NON_FINITE_OUTPUT))


@pytest.mark.parametrize("method", list(METHODS))
def test_no_interior_extremum_when_V_vanishes(method):
    """eps = 0 and equal spheres of equal density: V = 0 at every R (NO_EXTREMUM)."""
    options = options_for(method)
    for groups in (dict(xi=0.5, delta=3.5, eps=0.0), dict(xi=1.0, delta=3.5, eps=1.0)):
        peak = maximize_over_R(**groups, method=method, **options)
        assert peak.status & Status.NO_EXTREMUM and np.isnan(peak.R_x) and peak.V_x == 0


# ----------------------------------------------------------------------------- cross-checks
@pytest.mark.parametrize("model", list(MODELS))
def test_exact_agrees_with_harmonics_16(model):
    rng = np.random.default_rng(5)
    n = 200
    xi = rng.uniform(0.2, 3.0, n)
    gap = rng.uniform(0.8, 4.0, n)
    groups = dict(xi=xi, delta=1 + xi + gap, eps=rng.uniform(0.0, 0.9, n) * gap,
                  R=10 ** rng.uniform(-1.5, 1.5, n), sigma_a=rng.uniform(0.2, 3, n),
                  sigma_b=rng.uniform(0.2, 3, n))
    solution = ts.solution(**groups, model=model, method="exact")
    exact = solution.V
    harmonic = ts.solution(**groups, model=model, method="harmonics", harmonics=16).V
    # relative to |V|, floored at the size of the velocity oscillation (V can cross zero)
    amplitude = np.abs(solution.U1c) + np.abs(exact)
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
    (RETARDED, dict(xi=0.6, delta=3.2, eps=1.2, R=2.0, sigma_a=1.0, sigma_b=0.5)),
    ("oseen-dipole-streaming", dict(xi=0.5, delta=3.5, eps=1.5, R=3.0)),
])
@pytest.mark.parametrize("strategy", ["shooting", "transient"])
def test_exact_agrees_with_time_stepping(model, groups, strategy):
    """Independent treatment of Eq. 2.5: solve_ivp with tight tolerances (also for a model
    with frequency-dependent coefficients and a steady force)."""
    swimmer = Swimmer.from_groups(**groups)
    reference = time_stepping_velocity(swimmer, model, strategy=strategy, rtol=1e-11)
    assert float(solve(swimmer, model, "exact").V) == pytest.approx(reference, rel=1e-7)


def truncated_galerkin(swimmer, model):
    """The first-harmonic approximation by another route: harmonic balance of order 1 with
    Z, M and I themselves truncated to harmonics 0 and 1 (Sec. III), from quadrature."""
    samples = 256
    friction, mass, drive = sample_coefficients(swimmer, get_model(model), samples)
    truncated = []
    for values in (friction, mass, drive):
        c = np.fft.rfft(values, axis=-1)
        c[..., 2:] = 0
        truncated.append(np.fft.irfft(c, n=samples, axis=-1))
    u = harmonic_balance_coefficients(*truncated, swimmer.omega, 1)
    unit = (swimmer.a * swimmer.omega)[..., None]
    return u[..., 1:] / unit  # u_0, u_1


@pytest.mark.parametrize("model", [*MODELS.values(), RETARDED], ids=lambda m: m.name)
def test_first_harmonic_is_the_truncated_galerkin_solution(spread, model):
    """V^(1) and its U_1c, U_1s (Eqs. 3.3-3.5, with the parenthesis of docs/errata.md
    ``eq-3.3`` and, for the test model, a mean impetus I_0) equal the order-1 Galerkin
    solution with truncated coefficient functions."""
    first = solve(spread, model, "first-harmonic")
    u = truncated_galerkin(spread, model)
    scale = np.abs(u).sum(-1)
    np.testing.assert_allclose(first.coefficients[..., 0].real / scale, u[..., 0].real / scale,
                               atol=1e-12)
    np.testing.assert_allclose(first.coefficients[..., 1] / scale, u[..., 1] / scale, atol=1e-12)


@pytest.mark.parametrize("model", PAPER_MODELS)
def test_first_harmonic_closed_form_equals_quadrature_route(spread, model):
    closed = solve(spread, model, "first-harmonic")
    numeric = solve(spread, model, "first-harmonic", moments="quadrature", samples=512)
    assert closed.options["moments"] == "closed-form"
    assert numeric.options["moments"] == "quadrature"
    np.testing.assert_allclose(closed.V, numeric.V, rtol=1e-9, atol=1e-13)


def test_first_harmonic_of_a_model_without_closed_forms_uses_quadrature(spread):
    result = solve(spread, RETARDED, "first-harmonic")
    assert result.options["moments"] == "quadrature" and result.scaling is None
    with pytest.raises(ValueError, match="retarded-test"):
        solve(spread, RETARDED, "first-harmonic", moments="closed-form")
    np.testing.assert_allclose(quadrature_moments(spread, RETARDED).I0, result.moments.I0)


def test_harmonics_1_is_not_the_first_harmonic():
    """N = 1 keeps the second harmonics of Z and M (the full convolution): it differs from
    V^(1) by more than a per cent here, and its error estimate (against N = 2) covers its
    distance to the exact value."""
    first = ts.solution(**CASE_1)
    one = ts.solution(**CASE_1, method="harmonics", harmonics=1)
    exact = ts.solution(**CASE_1, method="exact")
    assert abs(float(one.V) / float(first.V) - 1) > 0.01
    assert np.isfinite(one.error_estimate) and one.error_estimate >= abs(one.V - exact.V)
    assert one.status & Status.NOT_CONVERGED


@pytest.mark.parametrize("method", ["harmonics", "exact"])
@pytest.mark.parametrize("model", [*MODELS.values(), RETARDED], ids=lambda m: m.name)
def test_solution_satisfies_equation_of_motion(method, model):
    """Residual of Eq. 2.5 for the returned U(t), on a grid finer than the solver's."""
    swimmer = swimmer_spread(11, n=12, near_contact=False)
    result = solve(swimmer, model, method, **options_for(method, 24))
    samples = 512
    friction, mass, drive = sample_coefficients(swimmer, get_model(model), samples)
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


@pytest.mark.parametrize("method", ["first-harmonic", "harmonics", "exact"])
def test_methods_agree_on_a_model_with_a_steady_force(method):
    """The test model's mean impetus is not zero: every method carries it (I_0 in Eq. 3.3,
    P_0 = J_0/g_0 in the exact solution, the k = 0 row of harmonic balance)."""
    groups = dict(xi=0.6, delta=3.2, eps=np.array([0.0, 0.4, 1.2]), R=2.0, sigma_a=1.0,
                  sigma_b=0.5)
    swimmer = Swimmer.from_groups(**groups)
    reference = solve(swimmer, RETARDED, "harmonics", harmonics=24).V
    V = solve(swimmer, RETARDED, method, **options_for(method, 16)).V
    rtol = 0.05 if method == "first-harmonic" else 1e-9  # V^(1) is an approximation
    np.testing.assert_allclose(V, reference, rtol=rtol, atol=1e-15)
    assert V[0] == 0.0  # no stroke, no force


# ----------------------------------------------------------------------------- special cases
@pytest.mark.parametrize("method", list(METHODS))
@pytest.mark.parametrize("model", list(MODELS))
def test_zero_amplitude_gives_exactly_zero(method, model):
    V = ts.velocity(xi=0.5, delta=3.5, eps=0.0, R=2.0, model=model, method=method)
    assert V == 0.0 and not np.signbit(V)


@pytest.mark.parametrize("method", list(METHODS))
@pytest.mark.parametrize("model", list(MODELS))
def test_equal_spheres_do_not_swim(method, model):
    V = ts.velocity(xi=1.0, delta=3.0, eps=0.9, R=[0.3, 3.0], sigma_a=0.7, sigma_b=0.7,
                    model=model, method=method)
    assert np.max(np.abs(V)) < 1e-14


def test_harmonics_converge_exponentially():
    exact = ts.velocity(**CASE_1, method="exact")
    errors = [abs(float(ts.solution(**CASE_1, method="harmonics", harmonics=N).V) - exact)
              for N in (4, 8, 12, 16)]
    assert all(later < earlier / 10 for earlier, later in zip(errors, errors[1:]))


def test_error_estimates_bound_the_error():
    truth = float(ts.velocity(**CASE_1, method="harmonics", harmonics=40))
    exact = ts.solution(**CASE_1, method="exact")
    assert abs(float(exact.V) - truth) <= float(exact.error_estimate) < 1e-12
    for N in (1, 2, 4, 8, 12):
        result = ts.solution(**CASE_1, method="harmonics", harmonics=N)
        assert abs(float(result.V) - truth) <= float(result.error_estimate), N
    assert np.isnan(ts.solution(**CASE_1).error_estimate)


def test_exact_error_estimate_bounds_the_error_on_random_swimmers():
    """exact's own estimate bounds its error on random swimmers (touching excluded, where
    order 40 is not yet converged) against two references: a fixed 1024-sample solution
    (16 times the finest level exact chose here) and harmonic balance of order 40.
    Measured: the error is at most 0.06 of the estimate (median 0.01), which is mostly the
    rounding floor; the references' own errors are of that size too."""
    swimmer = swimmer_spread(21, n=60, near_contact=False)
    exact = solve(swimmer, "oseen-dipole", "exact")
    # flagged only where the estimate (then the rounding floor) exceeds rtol |V|
    loose = exact.error_estimate > ExactPeriodic.rtol * np.abs(exact.V)
    np.testing.assert_array_equal(exact.converged, ~loose)
    assert 0 < loose.sum() < 20
    samples = 1024
    friction, mass, drive = (np.ascontiguousarray(c) for c in np.broadcast_arrays(
        *OSEEN_DIPOLE.coefficients(phase_grid(samples), swimmer.expand())))
    U, _, _ = periodic_velocity(friction, mass, drive, swimmer.omega, modes_for(samples),
                                OSEEN_DIPOLE.mean_impetus(swimmer))
    fixed = U.mean(-1) / (swimmer.a * swimmer.omega)
    galerkin = solve(swimmer, "oseen-dipole", "harmonics", harmonics=40).V
    for reference in (fixed, galerkin):
        assert np.all(np.abs(exact.V - reference) <= exact.error_estimate)


def test_exact_flags_not_converged_at_max_samples():
    """Fig. 5's touching swimmer held to 32 phase samples cannot reach rtol = 1e-13: flagged
    NOT_CONVERGED (untrusted, its estimate in the note), and the estimate still bounds the
    error against 4096 samples."""
    groups = dict(xi=0.5, delta=3.5, eps=2.0, R=3.117)
    coarse = ts.solution(**groups, method=ExactPeriodic(rtol=1e-13, max_samples=32))
    assert int(coarse.status) == int(Status.NOT_CONVERGED) and not coarse.converged
    assert "not converged" in str(coarse.notes) and coarse.coefficients.shape[-1] == 17
    fine = ts.solution(**groups, method=ExactPeriodic(rtol=1e-13, max_samples=4096))
    # converged to the rounding floor, which is above 1e-13 |V| here: flagged as well
    assert fine.status == int(Status.NOT_CONVERGED) and fine.coefficients.shape[-1] < 2049
    assert ts.solution(**groups, method=ExactPeriodic(max_samples=4096)).status == 0
    assert abs(float(coarse.V - fine.V)) <= float(coarse.error_estimate)


def test_not_converged_means_the_same_in_exact_and_harmonics():
    """NOT_CONVERGED in both: the error estimate, never below the rounding floor of the
    mean (8 eps max|U|), exceeds rtol |V|.  At rtol = 1e-15 an easy point is resolved to
    that floor by both, and both flag it: the value is good to the floor, not to 1e-15
    (issue 20: an estimate at the floor used to pass unflagged); at rtol = 1e-11, above
    the floor of 1.4e-12 |V|, neither does.  Harmonic balance's larger floor at stiff rows is its own rounding loss and is
    flagged at the default rtol."""
    groups = dict(xi=0.5, delta=6.0, eps=0.5, R=1.0)
    exact = ts.solution(**groups, method="exact", rtol=1e-15)
    harmonics = ts.solution(**groups, method="harmonics", harmonics=24, rtol=1e-15)
    for result in (exact, harmonics):
        assert result.status == int(Status.NOT_CONVERGED)
        assert 1e-15 * abs(float(result.V)) < float(result.error_estimate) < 1e-15
    assert abs(float(exact.V - harmonics.V)) <= max(exact.error_estimate,
                                                    harmonics.error_estimate)
    assert ts.solution(**groups, method="exact", rtol=1e-11).status == 0
    assert ts.solution(**groups, method="harmonics", harmonics=24, rtol=1e-11).status == 0
    stiff = ts.solution(xi=20.0, delta=22.5, eps=0.5, R=1e4, method="harmonics")
    assert stiff.status & Status.NOT_CONVERGED


def test_exact_chooses_its_resolution_from_rtol():
    """Easy points stop at the first level, touching spheres need more; a tighter rtol
    costs more samples; a point's result does not depend on the others solved with it."""
    easy = dict(xi=0.5, delta=6.0, eps=0.5, R=1.0)
    hard = dict(xi=0.5, delta=3.5, eps=2.0, R=1.0)
    assert ts.solution(**easy, method="exact").coefficients.shape[-1] == 17  # 32 samples
    assert ts.solution(**hard, method="exact").coefficients.shape[-1] > 17
    loose = ts.solution(**hard, method="exact", rtol=1e-4).coefficients.shape[-1]
    tight = ts.solution(**hard, method="exact", rtol=1e-13).coefficients.shape[-1]
    assert loose < tight
    both = ts.solution(xi=0.5, delta=[6.0, 3.5], eps=[0.5, 2.0], R=1.0, method="exact")
    for i, alone in enumerate((easy, hard)):
        assert both.V[i] == ts.solution(**alone, method="exact").V


def test_exact_below_the_rounding_floor_says_so():
    """At R = 1e-16 (bare masses) the mean is ~1e-19 of an oscillation of order 1: the exact
    value is rounding noise, flagged, and its error estimate covers the true value (the
    limit V ~ R, from R = 1e-4 and 1e-5 where V is resolved)."""
    groups = dict(xi=0.5, delta=3.5, eps=2.0, model="oseen")
    # good to their rounding floor, 3e-9 and 3e-8 relative (flagged against rtol 1e-10)
    resolved = ts.solution(**groups, R=np.array([1e-4, 1e-5]), method="exact").V
    slope = resolved / np.array([1e-4, 1e-5])
    assert slope[1] == pytest.approx(slope[0], rel=1e-3)
    truth = slope[1] * 1e-16
    result = ts.solution(**groups, R=1e-16, method="exact")
    assert result.status & Status.ROUNDING_FLOOR and not result.converged
    assert abs(float(result.V) - truth) <= float(result.error_estimate)
    with pytest.warns(ts.TrustWarning, match="rounding floor"):
        ts.velocity(**groups, R=1e-16, method="exact")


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
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ts.TrustWarning)  # exact: rounding noise, flagged
            result = ts.solution(xi=0.5, delta=3.5, eps=1.5, R=2.0, sigma_a=0.0, sigma_b=0.0,
                                 model="oseen", method=method, **options_for(method))
        assert abs(float(result.V)) < 1e-15 and result.status & Status.NO_INERTIA


# ----------------------------------------------------------------------------- method objects
def test_methods_are_registered_by_name():
    assert list(METHODS) == ["first-harmonic", "harmonics", "exact"]
    assert METHODS["exact"] is ExactPeriodic and METHODS["harmonics"] is HarmonicBalance
    assert resolve_method("harmonics", harmonics=3) == HarmonicBalance(harmonics=3)
    assert resolve_method(ExactPeriodic(rtol=1e-6), max_samples=64) == ExactPeriodic(
        rtol=1e-6, max_samples=64)
    assert FirstHarmonic().options() == {"moments": "auto", "samples": 256}


@pytest.mark.parametrize("method, option, taken", [
    ("exact", "harmonics", "rtol, max_samples"),
    ("first-harmonic", "harmonics", "moments, samples"),
    ("harmonics", "rtol_typo", "harmonics, rtol, estimate_error"),
])
def test_an_option_a_method_does_not_take_is_refused(method, option, taken):
    with pytest.raises(ValueError, match=f"takes no option '{option}'; its options: {taken}"):
        ts.velocity(**CASE_1, method=method, **{option: 3})


@pytest.mark.parametrize("method, options, name", [
    ("harmonics", {"harmonics": 0}, "harmonics"), ("harmonics", {"harmonics": 2.5}, "harmonics"),
    ("harmonics", {"harmonics": True}, "harmonics"), ("exact", {"rtol": 0}, "rtol"),
    ("exact", {"max_samples": 100}, "max_samples"), ("first-harmonic", {"moments": "x"}, "moments"),
])
def test_invalid_option_values_name_the_option(method, options, name):
    with pytest.raises(ValueError, match=name):
        ts.velocity(**CASE_1, method=method, **options)


def test_a_method_object_carries_its_options():
    swimmer = Swimmer.from_groups(**CASE_1)
    by_object = solve(swimmer, OSEEN_DIPOLE, HarmonicBalance(harmonics=12))
    by_name = solve(swimmer, "oseen-dipole", "harmonics", harmonics=12)
    assert by_object.V == by_name.V and by_object.harmonics == 12
    assert by_object.options == {"harmonics": 12, "rtol": 1e-6, "estimate_error": True}


def test_fourier_coefficients_of_the_solution_solve_eq_2_5():
    """The exact solution's coefficients, as the U(t) they define, satisfy Eq. 2.5 on a grid
    finer than the one they came from: d/dt(M U) + Z U - I is at rounding (5.7e-14 of
    max|I| measured; a phase error of 1e-3 rad per harmonic gives 1e-3), with Z, M, I from
    the model and d/dt(M U) spectral; and they are harmonic balance's (order 24: an
    independent method, converged to ~2e-11 at touching)."""
    result = ts.solution(**CASE_1, method="exact")
    swimmer = result.swimmer
    samples = 512
    tau = phase_grid(samples)
    # U(tau) = a omega [u_0 + 2 Re sum_k u_k e^{ik tau}] (the coefficients' definition)
    U = np.fft.irfft(result.coefficients * samples, n=samples) * float(swimmer.a * swimmer.omega)
    Z, M, I = np.broadcast_arrays(*OSEEN_DIPOLE.coefficients(tau, swimmer.expand()))
    k = np.arange(samples // 2 + 1)
    rate = float(swimmer.omega) * np.fft.irfft(1j * k * np.fft.rfft(M * U), n=samples)
    assert np.max(np.abs(rate + Z * U - I)) < 1e-12 * np.max(np.abs(I))
    galerkin = ts.solution(**CASE_1, method="harmonics", harmonics=24).coefficients
    np.testing.assert_allclose(result.coefficients[:galerkin.size], galerkin,
                               atol=1e-10 * np.max(np.abs(galerkin)))


def test_exact_massless_rows_beside_massive_ones():
    """A point without inertia solved with others keeps U = I/Z, and the others are what
    they are alone (periodic_velocity replaces the massless rows only)."""
    swimmer = Swimmer.from_groups(xi=0.5, delta=3.5, eps=1.5, R=2.0,
                                  sigma_a=np.array([0.0, 1.0, 0.0, 2.5]),
                                  sigma_b=np.array([0.0, 0.3, 0.0, 0.0]))
    together = solve(swimmer, "oseen", "exact")
    for i in range(4):
        alone = solve(swimmer[i:i + 1], "oseen", "exact")
        np.testing.assert_array_equal(together.V[i:i + 1], alone.V)
        assert together.status[i] == alone.status[0]
    assert np.all(together.status[[0, 2]] & Status.NO_INERTIA)
    assert not np.any(together.status[[1, 3]] & Status.NO_INERTIA)
    assert np.all(np.abs(together.V[[0, 2]]) < 1e-15)
    # the massive rows against harmonic balance of high order (an independent route)
    reference = solve(swimmer[[1, 3]], "oseen", "harmonics", harmonics=40)
    np.testing.assert_allclose(together.V[[1, 3]], reference.V, rtol=1e-9)
