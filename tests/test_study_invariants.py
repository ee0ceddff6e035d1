"""Invariants of the study tables that deliberate mutations slipped past (issue 20): the row
order of a sweep, and the non-finite guard of every optimum."""

from __future__ import annotations

import itertools

import numpy as np

from twosphere_cli.solvers import Status, flag_non_finite
from twosphere_cli.studies import sweeps
from twosphere_cli.studies import optimize
from twosphere_cli.studies.optimize import maximize_over_R


def test_sweep_rows_are_the_cartesian_product_last_group_fastest():
    """Two and three leading groups given as lists (``meshgrid`` with ``indexing="xy"``
    swaps the first two, which one list and scalars cannot show): the rows are those of
    :func:`itertools.product`, in its order."""
    values = {"xi": [0.3, 0.5], "delta": [3.0, 4.0, 5.0], "eps": [0.1, 0.2, 0.3, 0.4],
              "R": 2.0, "sigma_a": [1.0, 2.0], "sigma_b": 1.0}
    points = sweeps.combine(values)
    lists = [np.atleast_1d(v) for v in values.values()]
    expected = np.array(list(itertools.product(*lists)))
    got = np.column_stack([points[k] for k in values])
    np.testing.assert_array_equal(got, expected)


def test_one_non_finite_value_is_enough_to_flag_a_row():
    """``flag_non_finite`` flags a row where any one of the values is not finite."""
    status = flag_non_finite(np.zeros(4, dtype=np.int64), np.array([1.0, np.nan, 1.0, np.inf]),
                             np.array([1.0, 1.0, np.nan, np.nan]))
    np.testing.assert_array_equal(status != 0, [False, True, True, True])
    assert np.all(status[1:] & Status.NON_FINITE_OUTPUT)
    explained = flag_non_finite(np.array([int(Status.NO_EXTREMUM)]), np.array([np.nan]),
                                np.array([0.0]))
    assert explained[0] == int(Status.NO_EXTREMUM)  # already explained: not flagged twice


def test_extreme_peaks_with_a_non_finite_value_carry_a_status():
    """Peaks of extreme swimmers (distances and densities over 600 decades): wherever
    ``R_x`` or ``V_x`` is not finite, the row has a status (an untrusted or explaining one)."""
    rng = np.random.default_rng(11)
    n = 4000
    xi = 10 ** rng.uniform(-3, 3, n)
    delta = (1 + xi) * (1 + 10 ** rng.uniform(-6, 300, n))
    eps = rng.uniform(0, 1, n) * (delta - 1 - xi)
    sigma = 10 ** rng.uniform(-300, 300, (2, n))
    with np.errstate(all="ignore"):
        found = maximize_over_R(xi=xi, delta=delta, eps=eps, sigma_a=sigma[0],
                                sigma_b=sigma[1], method="first-harmonic")
    bad = ~np.isfinite(found.R_x) | ~np.isfinite(found.V_x)
    assert bad.sum() > 10  # the test sees such rows
    assert np.all(found.status[bad] != 0)


# ------------------------------------------- batched, warm-started optima (issue 24)
def _optimum_columns(found):
    return np.column_stack([found.xi_x, found.R_xx, found.V_xx])


def test_warm_started_batched_exact_optimum_is_the_full_search_s():
    """The exact optimum searched near the first-harmonic one, for two models in one batch,
    is the one of the full scans (12 radius ratios x 5 scale numbers, one model at a time)
    to the search's tolerance: ``xi_x``, ``R_xx`` to 1e-5 relative (xtol 1e-6 in a flat
    maximum), ``V_xx`` to 1e-9, the same statuses.  Also where the warm scan is made too
    narrow to hold the optimum (the bracket search then follows it out of the scan)."""
    delta = np.array([2.3, 3.5, 8.0])
    models = ["oseen-dipole", "oseen-star"]
    search = dict(method="exact", grid=12, xtol=1e-6)
    batched = optimize.optimize_radius_ratios(delta, models=models, **search)
    for model, warm in zip(models, batched):
        full = optimize.optimize_radius_ratio(delta, model=model, warm_start=False, **search)
        np.testing.assert_array_equal(warm.status, full.status)
        np.testing.assert_allclose(_optimum_columns(warm)[:, :2], _optimum_columns(full)[:, :2],
                                   rtol=1e-5)
        np.testing.assert_allclose(warm.V_xx, full.V_xx, rtol=1e-9)
        np.testing.assert_array_equal(warm.eps, full.eps)


def test_the_newton_search_ends_every_warm_start_of_the_paper(monkeypatch):
    """On the paper's optimizations the joint Newton search settles every point (no nested
    search after the first-harmonic start), in at most 4 iterations of 6 solves."""
    delta = np.geomspace(2.25, 10.0, 12)
    calls, iterations = [], []
    original = optimize._optimize_xi

    def counted(*args, **kwargs):
        calls.append(kwargs["grid"])
        return original(*args, **kwargs)

    monkeypatch.setattr(optimize, "_optimize_xi", counted)
    for sigma in (1.0, 0.5):
        optimize.optimize_radius_ratios(delta, sigma_a=sigma, sigma_b=sigma,
                                        models=["oseen-dipole", "oseen-star"], method="exact",
                                        grid=12, xtol=1e-6,
                                        progress=lambda label, done: iterations.append(done))
    assert calls == [24, 24]  # the first-harmonic starts only
    steps = [done for done in iterations if done < 1]  # not the end of each search
    assert 2 * 3 <= len(steps) <= 2 * 4


def test_the_newton_search_ends_every_peak_over_R_of_the_paper(monkeypatch):
    """The exact peak over ``R`` of Figs. 6-7 (the Hubert swimmer, eps up to touching):
    Newton in ``log R`` from ``R_x^(1)`` settles every point (the search takes none), at
    the peak the search finds: ``V_x`` to 1e-10, ``R_x`` to 1e-6."""
    eps = np.linspace(0.025, 1.875, 25)
    groups = dict(xi=0.625, delta=3.5, eps=eps, sigma_a=8.0, sigma_b=8.0, method="exact")
    searched = []
    original = optimize._searched_peak

    def counted(solvers, index, *args, **kwargs):
        searched.append(len(index))
        return original(solvers, index, *args, **kwargs)

    monkeypatch.setattr(optimize, "_searched_peak", counted)
    newton = optimize.maximize_over_R(**groups)
    assert searched == []
    monkeypatch.setattr(optimize, "NEWTON_TRUST", 0.0)  # Newton gives every point up
    search = optimize.maximize_over_R(**groups)
    assert searched == [eps.size]
    np.testing.assert_array_equal(newton.status, 0)
    np.testing.assert_array_equal(search.status, 0)
    np.testing.assert_allclose(newton.V_x, search.V_x, rtol=1e-10)
    np.testing.assert_allclose(newton.R_x, search.R_x, rtol=1e-6)


def test_a_warm_scan_that_misses_the_optimum_follows_it(monkeypatch):
    """Where the Newton search gives a point up (here: every step beyond its trust), the
    nested search takes it from the warm scan.  With a scan of +-1e-4 around ``xi_x^(1)``
    (the exact ``xi_x`` is 0.1-0.4 % away) and 1.001 around ``R_x^(1)`` (the exact ``R_xx``
    is 0.3-2 % above), scipy's bracket search carries that search out of the scan to the
    optimum the Newton search finds."""
    delta = np.array([2.3, 3.5])
    search = dict(method="exact", grid=12, xtol=1e-6)
    wide = optimize.optimize_radius_ratio(delta, **search)
    monkeypatch.setattr(optimize, "NEWTON_TRUST", 1e-12)
    monkeypatch.setattr(optimize, "WARM_XI_WIDTH", 1e-4)
    monkeypatch.setattr(optimize, "WARM_R_BRACKET", 1.001)
    narrow = optimize.optimize_radius_ratio(delta, **search)
    np.testing.assert_array_equal(narrow.status, wide.status)
    np.testing.assert_allclose(_optimum_columns(narrow)[:, :2], _optimum_columns(wide)[:, :2],
                               rtol=1e-5)
    np.testing.assert_allclose(narrow.V_xx, wide.V_xx, rtol=1e-9)


def test_a_first_harmonic_optimum_at_the_edge_gets_the_full_search(monkeypatch):
    """Where the first-harmonic optimum is not interior (here: forced to carry a status)
    the exact one is searched with the full scans, never near a point that is not a
    maximum; the result is the same as without a warm start."""
    delta = np.array([3.5])
    search = dict(method="exact", grid=12, xtol=1e-6)
    calls = []
    original = optimize._optimize_xi

    def flagged(solvers_at, index, scan_range, limits, **kwargs):
        found = original(solvers_at, index, scan_range, limits, **kwargs)
        calls.append(kwargs["grid"])
        if len(calls) == 1:  # the first-harmonic start: mark it untrustworthy
            found["status"] = found["status"] | int(Status.AT_EDGE)
        return found

    monkeypatch.setattr(optimize, "_optimize_xi", flagged)
    found = optimize.optimize_radius_ratio(delta, **search)
    assert calls == [24, 12]  # the start, then the full scan (not the 3-point warm scan)
    monkeypatch.undo()
    full = optimize.optimize_radius_ratio(delta, warm_start=False, **search)
    np.testing.assert_allclose(found.xi_x, full.xi_x, rtol=1e-12)
    np.testing.assert_array_equal(found.status, full.status)


def test_a_search_does_not_evaluate_its_scan_again():
    """``find_minimum`` starts from three points of the scan (or of the bracket search)
    whose values are known: they are passed on, not evaluated again (the nested optimum
    over ``xi`` and ``R`` paid for them twice at each level).  The maxima are those of
    the functions.  (A bracket search from an end of the scan still evaluates its own
    start, two points of which are the scan's: rare in the warm-started optima.)"""
    centre = np.array([0.37, 0.61])
    evaluated = []

    def magnitude(x, index):
        evaluated.append(np.column_stack([index, x]))
        return 1.0 / (1.0 + (x - centre[index]) ** 2)

    found = optimize.search_extremum(magnitude, np.zeros(2), np.ones(2), grid=9, xtol=1e-10)
    np.testing.assert_allclose(found.x, centre, atol=1e-8)
    np.testing.assert_array_equal(found.status, 0)
    assert len(evaluated[0]) == 2 * 9  # the scan: one vectorized call of every node
    scan = {tuple(pair) for pair in evaluated[0]}
    later = {tuple(pair) for pair in np.concatenate(evaluated[1:])}
    assert not scan & later, "a point of the scan was evaluated again"


def test_a_vectorized_scan_finds_what_one_call_a_node_finds():
    """The scan evaluates every node in one call (each point's value is its own): the
    optimum, its value and the best point recorded are those of one call per node, also for
    :func:`~twosphere_cli.studies.optimize.maximize`, whose function takes one abscissa a
    point (called once per repetition of a point)."""
    centre = np.array([0.78, 0.8, 0.82])  # the larger of two maxima (the other at 0.1)

    def func(x):
        return 0.5 * np.exp(-((x - 0.1) / 0.1) ** 2) + np.exp(-((x - centre) / 0.1) ** 2)

    x, value = optimize.maximize(func, np.zeros(3), np.ones(3), grid=9, xtol=1e-12)
    np.testing.assert_array_equal(value, func(x))
    dense = np.linspace(0, 1, 200001)[:, None]
    np.testing.assert_allclose(x, dense[np.argmax(func(dense), axis=0), 0], atol=1e-5)
    for k in range(3):  # each point alone: the same bits
        alone_x, alone_value = optimize.maximize(
            lambda t, k=k: 0.5 * np.exp(-((t - 0.1) / 0.1) ** 2) + np.exp(
                -((t - centre[k]) / 0.1) ** 2), 0.0, 1.0, grid=9, xtol=1e-12)
        assert x[k] == alone_x and value[k] == alone_value
    best = optimize._BestSeen(2)  # rows repeated: the largest value, the first of equals
    best.record(np.array([1.0, 2.0, 3.0, 4.0]), np.array([0, 0, 1, 1]),
                np.array([5.0, 5.0, np.nan, 2.0]), V=np.array([10.0, 20.0, 30.0, 40.0]))
    np.testing.assert_array_equal(best.x, [1.0, 4.0])
    np.testing.assert_array_equal(best.payload["V"], [10.0, 40.0])


def test_known_start_evaluates_what_it_does_not_know():
    """The known values answer only calls at exactly their abscissae, in order."""
    calls = []

    def func(x):
        calls.append(x.copy())
        return x * 2.0

    known = optimize._known_start(func, (np.array([1.0, 2.0]), np.array([3.0, 4.0])),
                                  (np.array([-1.0, -1.0]), np.array([-2.0, -2.0])))
    np.testing.assert_array_equal(known(np.array([1.0, 2.0])), [-1.0, -1.0])
    np.testing.assert_array_equal(known(np.array([3.0, 5.0])), [6.0, 10.0])  # not the known
    np.testing.assert_array_equal(known(np.array([3.0, 4.0])), [6.0, 8.0])  # queue is spent
    assert len(calls) == 2


def test_the_value_at_a_searched_peak_is_the_solver_s_there():
    """``V_x`` and the status at ``R_x`` are taken from the search's own evaluation where it
    ended on one (not solved again): they are what a fresh solve at ``R_x`` gives."""
    from twosphere_cli.physics.parameters import Swimmer
    from twosphere_cli.solvers import solve

    groups = dict(xi=np.array([0.4, 0.56, 0.8]), delta=3.5, eps=1.5)
    peak = maximize_over_R(**groups, method="exact")
    fresh = solve(Swimmer.from_groups(R=peak.R_x, **groups), "oseen-dipole", "exact")
    np.testing.assert_allclose(peak.V_x, fresh.V, rtol=1e-14)
    np.testing.assert_array_equal(peak.status, fresh.status & ~int(Status.NO_INERTIA))
    best = optimize.optimize_radius_ratio(np.array([3.5, 6.0]), method="exact", grid=12,
                                          xtol=1e-6)
    again = maximize_over_R(xi=best.xi_x, delta=np.array([3.5, 6.0]), eps=best.eps,
                            method="exact", bracket=3.0, grid=3)
    np.testing.assert_allclose(again.V_x, best.V_xx, rtol=1e-9)
    np.testing.assert_allclose(again.R_x, best.R_xx, rtol=1e-5)
