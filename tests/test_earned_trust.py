"""Issue 20, items 1-6: no number is called trusted that is not.

Each test checks a value against a route independent of the code that produced it (a
limiting law of the paper, a definition, a finer solution, another search) and fails
without its fix (each was checked by reverting the fix once).
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

import twosphere_cli as ts
from twosphere_cli.physics.parameters import Swimmer
from twosphere_cli.solvers import ExactPeriodic, HarmonicBalance, Status, solve
from twosphere_cli.studies.asymptotics import (asymptotic_high_frequency, asymptotic_velocity,
                                               small_amplitude_peak, small_amplitude_velocity)
from twosphere_cli.studies.optimize import (maximize_over_R, optimize_radius_ratio,
                                            reversal_over_R)

NOT_CONVERGED = int(Status.NOT_CONVERGED)


# ------------------------------------------------------------- 1. estimate against status
def _trusted_within(solution, reference, rtol):
    """Every value is within ``rtol`` of the reference or carries NOT_CONVERGED."""
    V, status = np.ravel(solution.V), np.ravel(solution.status)
    off = np.abs(V - reference) > rtol * np.abs(reference)
    return np.all(~off | (status & NOT_CONVERGED != 0))


def _limit(R, V, order):
    """Richardson's limit of ``V R^order`` from two points: the law's next term is smaller
    by ``1/R^2`` at large ``R`` (``order = 1``) and by ``R^2`` at small ``R``
    (``order = -1``), as in ``A R/(B + C R^2)``."""
    scaled = V * R**order
    ratio = (R[1] / R[0]) ** (2 * order)  # the correction falls by this factor
    return scaled[1] + (scaled[1] - scaled[0]) / (ratio - 1)


def test_exact_flags_a_value_good_only_to_its_rounding_floor_at_large_R():
    """``velocity --xi 0.5 --delta 3.5 --eps 2 --R 1e13,2e13 --method exact``: ``V R`` tends
    to a constant at large ``R`` (Eq. 6.4's ``1/R`` law), extrapolated from ``R = 1e4,
    1e5``; the tool's value at 2e13 is 1 % off with an estimate at half of ``|V|`` (the
    rounding floor of the oscillation): not converged, and said so, wherever the value is
    off by more than the method's tolerance."""
    R = np.array([1e4, 1e5, 1e6, 1e9, 1e13, 2e13])
    solution = ts.solution(xi=0.5, delta=3.5, eps=2.0, R=R, method="exact")
    reference = _limit(R[:2], solution.V[:2], 1) / R
    assert _trusted_within(solution, reference, rtol=ExactPeriodic.rtol)
    assert abs(solution.V[-1] / reference[-1] - 1) > 1e-3  # what the flag warns of
    assert np.all(solution.status[-2:] & NOT_CONVERGED)
    assert all("not converged" in note for note in solution.notes[-2:])


def test_exact_flags_a_value_good_only_to_its_rounding_floor_at_small_R():
    """``--xi 3 --delta 6.5 --eps 2.5 --R 1e-12`` (0.36 % off): ``V/R`` tends to a constant
    as ``R -> 0`` (Eq. 6.3's law), extrapolated from ``R = 1e-4, 1e-5``."""
    R = np.array([1e-4, 1e-5, 1e-8, 1e-12])
    solution = ts.solution(xi=3.0, delta=6.5, eps=2.5, R=R, method="exact")
    reference = _limit(R[:2], solution.V[:2], -1) * R
    assert _trusted_within(solution, reference, rtol=ExactPeriodic.rtol)
    assert abs(solution.V[-1] / reference[-1] - 1) > 1e-3
    assert solution.status[-1] & NOT_CONVERGED


@pytest.mark.parametrize("method", [ExactPeriodic(), HarmonicBalance(harmonics=8)])
def test_not_converged_is_exactly_an_estimate_above_the_tolerance(method):
    """The status says what the estimate says: ``NOT_CONVERGED`` where ``error_estimate >
    rtol |V|``, including estimates at (or just above) the rounding floor."""
    rng = np.random.default_rng(20)
    n = 400
    xi = rng.uniform(0.1, 3, n)
    delta = 1 + xi + rng.uniform(0.2, 6, n)
    eps = rng.uniform(0, 1, n) * (delta - 1 - xi)
    R = 10 ** rng.uniform(-8, 8, n)
    solution = solve(Swimmer.from_groups(xi=xi, delta=delta, eps=eps, R=R), "oseen-dipole",
                     method)
    finite = np.isfinite(solution.V)
    above = solution.error_estimate > method.rtol * np.abs(solution.V)
    flagged = (solution.status & NOT_CONVERGED) != 0
    np.testing.assert_array_equal(flagged[finite], above[finite])
    assert above.sum() > 20  # the test sees both kinds


# --------------------------------------------------------- 2. the laws at R beyond 1e155
@pytest.mark.parametrize("variant", ["oseen-star", "hubert"])
def test_asymptotic_curves_keep_their_one_over_R_law_where_R_squared_overflows(variant):
    """``V_as R`` tends to the high-frequency law of Eq. 6.4 (a separate closed form); at
    ``R = 1e200`` it was 0 (``R^2`` overflowed)."""
    groups = dict(xi=0.5, delta=3.5, eps=2.0, sigma_a=1.0, sigma_b=1.0, variant=variant)
    R = np.array([1e8, 1e155, 1e200, 1e300])
    law = asymptotic_high_frequency(R=R, **groups)
    np.testing.assert_allclose(asymptotic_velocity(R=R, **groups), law, rtol=1e-14)
    assert np.all(asymptotic_velocity(R=R, **groups) > 0)


def test_small_amplitude_and_first_harmonic_forms_keep_the_law_at_huge_R():
    """``V_2 -> A2 eps^2 / (C0 R)`` and ``V^(1) -> A/(C R)`` (Eqs. 6.7, 4.5 at large R)."""
    R = np.array([1e160, 1e250])
    peak = small_amplitude_peak(xi=0.5, delta=3.5)
    np.testing.assert_allclose(small_amplitude_velocity(xi=0.5, delta=3.5, eps=0.1, R=R),
                               peak.A2 * 0.01 / (peak.C0 * R), rtol=1e-14)
    scaling = ts.solution(xi=0.5, delta=3.5, eps=2.0, R=1.0).scaling
    np.testing.assert_allclose(scaling.velocity(R), scaling.A / (scaling.C * R), rtol=1e-14)


# ------------------------------------------------------------- 3. subnormal R
def test_R_independent_columns_do_not_move_at_subnormal_R():
    """``A, B, C, R_x, V_x`` do not depend on ``R`` (Eq. 4.5): at ``R = 1e-320`` they are
    those of ``R = 1`` (A was 116.437 for 116.409), and ``V = A R/B`` to the subnormal's
    own precision."""
    R = np.array([1.0, 1e-310, 1e-320, 5e-324])
    solution = ts.solution(xi=0.5, delta=3.5, eps=2.0, R=R)
    scaling = solution.scaling
    for name in ("A", "B", "C", "R_x", "V_x"):
        column = np.asarray(getattr(scaling, name))
        np.testing.assert_allclose(column, column[0], rtol=1e-13, err_msg=name)
    expected = scaling.A[0] * R / scaling.B[0]
    np.testing.assert_allclose(solution.V[1:], expected[1:], rtol=0,
                               atol=2 * np.finfo(float).smallest_subnormal)


def test_R_independent_columns_are_kept_at_the_largest_R():
    """At ``R = 1e308`` (``eta = 1e-308`` in the groups' units: ``(eta a)^3`` underflows)
    ``A, B, C, R_x, V_x`` are those of ``R = 1`` (they were inf and 0 under a NaN ``V``), and
    ``V`` keeps the ``1/R`` law of Eq. 6.4 down to a subnormal (it was NaN, then 0)."""
    R = np.array([1.0, 1e150, 1e300, 1e308])
    solution = ts.solution(xi=0.5, delta=3.5, eps=2.0, R=R)
    scaling = solution.scaling
    for name in ("A", "B", "C", "R_x", "V_x"):
        column = np.asarray(getattr(scaling, name))
        np.testing.assert_allclose(column, column[0], rtol=1e-13, err_msg=name)
    assert (solution.status == 0).all()
    law = solution.V[1] * R[1]  # V R at R = 1e150, where nothing is near a limit
    np.testing.assert_allclose(solution.V[2:] * R[2:], law, rtol=1e-13)


# ------------------------------------------------------------- 4. the peak before reversal
def test_reversal_reports_the_peak_not_a_node_of_its_scan():
    """``sweep --over eps --find reversal``: ``R_peak``, ``V_peak`` are the maximum of ``V``
    over ``R`` (found here by scipy's bounded Brent search on the solver), not the scan's
    node 13.3352; for Oseen-Dipole (no reversal) the closed form ``R_x = sqrt(B/C)``."""
    found = reversal_over_R(xi=0.5, delta=3.5, eps=np.array([0.5, 2.0]),
                            model="oseen-dipole-streaming", method="exact")

    def minus_V(log_R, eps):
        return -solve(Swimmer.from_groups(xi=0.5, delta=3.5, eps=eps, R=np.exp(log_R)),
                      "oseen-dipole-streaming", "exact").V

    for i, eps in enumerate((0.5, 2.0)):
        best = minimize_scalar(minus_V, bounds=(np.log(3), np.log(40)), args=(eps,),
                               method="bounded", options=dict(xatol=1e-9))
        # a flat maximum: its location from values good to 1e-10 is good to ~1e-5
        assert found.R_peak[i] == pytest.approx(np.exp(best.x), rel=1e-4)
        assert found.V_peak[i] == pytest.approx(-best.fun, rel=1e-9)
    assert not np.any(np.isclose(found.R_peak, 13.3352143216, rtol=1e-6))
    paper = reversal_over_R(xi=0.5, delta=3.5, eps=2.0, model="oseen-dipole")
    scaling = ts.solution(xi=0.5, delta=3.5, eps=2.0, R=1.0).scaling
    assert paper.status & Status.NO_REVERSAL
    assert paper.R_peak == pytest.approx(np.sqrt(scaling.B / scaling.C)[()], rel=1e-7)
    assert paper.V_peak == pytest.approx(scaling.V_x[()], rel=1e-12)


# ------------------------------------------------ 5. the extension's estimate is a bound
@pytest.mark.parametrize("eps, R", [(4.999, 1e4), (4.9, 1e4), (4.999, 1e5)])
def test_extension_error_estimate_bounds_the_error_near_contact_at_high_R(eps, R):
    """``xi = 0.5, delta = 6.5, eps = 4.999, R = 1e4``: the error was 8.3e-10 relative with
    an estimate of 6e-11 (the 32 samples aliased the coefficients; both truncations saw the
    same samples).  Reference: 4096 samples to rtol 1e-14."""
    swimmer = Swimmer.from_groups(xi=0.5, delta=6.5, eps=eps, R=R)
    solution = solve(swimmer, "oseen-dipole-streaming", "exact")
    reference = solve(swimmer, "oseen-dipole-streaming",
                      ExactPeriodic(rtol=1e-14, max_samples=4096))
    assert abs(solution.V - reference.V) <= solution.error_estimate
    # (beyond the streaming Reynolds number eps^2 R = 1 the extension is flagged besides)
    assert solution.status & ~int(Status.OUTSIDE_MODEL_RANGE) in (0, int(NOT_CONVERGED))


# ------------------------------------------------ 6. huge densities: the optimum exists
def test_optimum_at_huge_densities_is_the_heavy_sphere_limit():
    """``optimize --delta 3.5 --sigma-a 1e200 --sigma-b 1e200`` wrote ``V_xx = 0``, "V = 0
    identically" (``C ~ sigma^2`` overflowed).  For heavy spheres only ``sigma R`` matters:
    ``xi_x``, ``V_xx`` and ``sigma R_xx`` are those of ``sigma = 1e150``, where nothing
    overflows."""
    light = optimize_radius_ratio(3.5, sigma_a=1e150, sigma_b=1e150)
    for sigma in (1e200, 1e300):
        heavy = optimize_radius_ratio(3.5, sigma_a=sigma, sigma_b=sigma)
        assert heavy.status == 0 and light.status == 0
        assert heavy.V_xx == pytest.approx(light.V_xx, rel=1e-9)
        assert heavy.xi_x == pytest.approx(light.xi_x, rel=1e-6)
        assert heavy.R_xx * sigma == pytest.approx(light.R_xx * 1e150, rel=1e-6)


def test_exact_peak_at_huge_densities_is_found_not_refused():
    """``sweep --over eps --sigma-a 1e200 --sigma-b 1e200 --method exact`` said "R must be
    finite (got nan)": the closed-form guess ``R_x^(1)`` was 0 (``sqrt(B/inf)``)."""
    eps = np.array([0.5, 1.0])
    heavy = maximize_over_R(xi=0.5, delta=3.5, eps=eps, sigma_a=1e200, sigma_b=1e200,
                            method="exact")
    light = maximize_over_R(xi=0.5, delta=3.5, eps=eps, sigma_a=1e100, sigma_b=1e100,
                            method="exact")
    np.testing.assert_array_equal(heavy.status, 0)
    np.testing.assert_allclose(heavy.V_x, light.V_x, rtol=1e-8)
    np.testing.assert_allclose(heavy.R_x * 1e200, light.R_x * 1e100, rtol=1e-4)


# ------------------------------------------------------------- cosmetics with a meaning
@pytest.mark.parametrize("method", list(ts.METHODS))
def test_no_negative_zero_without_a_stroke(method):
    """``eps = 0`` gives ``V = 0`` exactly: as ``0``, not ``-0`` (which a table prints)."""
    solution = ts.solution(xi=0.5, delta=3.5, eps=np.array([0.0, 0.0]),
                           R=np.array([1.0, 30.0]), method=method)
    columns = [solution.V]
    if solution.scaling is not None:
        columns += [solution.scaling.A, solution.scaling.V_x]
    for column in columns:
        assert np.all(column == 0) and not np.any(np.signbit(column))


def test_a_nan_is_not_called_an_overflow():
    """The note of a non-finite value says inf or NaN, not "overflowed" alone (a model's NaN
    is not an overflow)."""
    note = ts.status_notes(np.array([int(Status.NON_FINITE_OUTPUT)]))[0]
    assert "inf or NaN" in note
