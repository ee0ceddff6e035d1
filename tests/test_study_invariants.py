"""Invariants of the study tables that deliberate mutations slipped past (issue 20): the row
order of a sweep, and the non-finite guard of every optimum."""

from __future__ import annotations

import itertools

import numpy as np

from twosphere_cli.solvers import Status, flag_non_finite
from twosphere_cli.studies import sweeps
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
